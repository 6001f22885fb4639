"""ONNX export and the torch-free runtime: the same actions and values as torch over real
episodes, no torch imported on the runtime path (policy_node, Navigator, curinav evaluate), and
one clear error for a file that is not a usable export."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
from conftest import ros_domain

from curinav_ros.cli.main import main
from curinav_ros.core.config import SimConfig
from curinav_ros.core.observation import observation_size
from curinav_ros.core.sim import NavSim
from curinav_ros.learning.eval.report import evaluate_checkpoint
from curinav_ros.runtime import Navigator, default_model_path, load_policy
from curinav_ros.runtime.models import ModelError
from curinav_ros.runtime.onnx_policy import OnnxPolicy
from curinav_ros.runtime.torch_policy import Policy

ROBOTS, STEPS = 50, 200  # 10,000 observations


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("onnx") / "generalist.onnx"
    assert main(["export", str(default_model_path()), "--onnx", "-o", str(path)]) == 0
    return path


def test_the_same_actions_and_values_as_torch_over_real_episodes(exported: Path) -> None:
    """50 robots x 200 steps of the generalist's own (randomized) simulator on map1, episodes
    restarting as they end, each runtime carrying its own LSTM state through."""
    ref, rt = Policy.load(default_model_path()), OnnxPolicy.load(exported)
    assert rt.sim_config == ref.sim_config
    sim = NavSim("map1", ROBOTS, ref.sim_config, max_steps=ref.sim_config.task.max_steps_eval)
    sim.reset(seed=11)
    obs = sim.obs.copy()
    ts, os_ = ref.initial_batch_state(ROBOTS), rt.initial_batch_state(ROBOTS)
    worst = {"probs": 0.0, "value": 0.0, "logits_rel": 0.0, "state": 0.0}
    episodes = 0
    for _ in range(STEPS):
        lt, vt, ts = ref.forward_batch(obs, ts)
        lo, vo, os_ = rt.forward_batch(obs, os_)
        np.testing.assert_array_equal(lt.argmax(axis=1), lo.argmax(axis=1))
        worst["probs"] = max(worst["probs"], float(np.abs(_softmax(lt) - _softmax(lo)).max()))
        worst["value"] = max(worst["value"], float(np.abs(vt - vo).max()))
        scale = np.maximum(np.abs(lt).max(axis=1, keepdims=True), 1.0)
        worst["logits_rel"] = max(worst["logits_rel"], float((np.abs(lt - lo) / scale).max()))
        gap = max(float(np.abs(a.numpy() - b).max()) for a, b in zip(ts, os_, strict=True))
        worst["state"] = max(worst["state"], gap)
        r = sim.step(lt.argmax(axis=1))
        ended = np.flatnonzero(r.terminated | r.truncated)
        if ended.size:  # new episodes: zero state in both
            episodes += ended.size
            ts = (ts[0].clone(), ts[1].clone())
            for s in ts:
                s[torch.from_numpy(ended)] = 0.0
            for s in os_:
                s[ended] = 0.0
            sim.reset_done()
        obs = sim.obs.copy()
    assert episodes > 0
    # float32 both: the same actions, values and probabilities within 1e-5; logits (up to some
    # tens) within 1e-5 of their scale, the carried LSTM state within 1e-4
    assert worst["probs"] < 1e-5 and worst["value"] < 1e-5 and worst["logits_rel"] < 1e-5, worst
    assert worst["state"] < 1e-4, worst


def _softmax(logits: np.ndarray) -> np.ndarray:
    e = np.exp(logits - logits.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


def test_act_matches_torch_with_the_state_carried(exported: Path) -> None:
    ref, rt = Policy.load(default_model_path()), OnnxPolicy.load(exported)
    rng = np.random.default_rng(3)
    for step in range(100):
        if step == 50:
            ref.reset(), rt.reset()
        obs = rng.uniform(0.0, 1.0, ref.obs_size).astype(np.float32)
        assert ref.act(obs) == rt.act(obs)
        np.testing.assert_allclose(rt.last_probs, ref.last_probs, atol=1e-5)
        assert rt.last_value == pytest.approx(ref.last_value, abs=1e-5)


def test_the_contract_is_in_the_metadata(exported: Path) -> None:
    meta = {p.key: p.value for p in onnx.load(str(exported)).metadata_props}
    assert (meta["num_beams"], meta["max_range"], meta["goal_encoding"]) == ("72", "7.0", "log")
    sim = SimConfig.from_dict(json.loads(meta["sim_config"]))
    obs_size = str(observation_size(72, sim.observation.visit_sectors))  # beams, visit sectors, goal
    assert (meta["forward_step"], meta["turn_step_deg"], meta["obs_size"]) == ("0.06", "8.0", obs_size)
    assert sim == Policy.load(default_model_path()).sim_config
    assert isinstance(load_policy(exported), OnnxPolicy)


def test_evaluate_runs_an_onnx_model_as_it_runs_the_checkpoint(exported: Path) -> None:
    a = evaluate_checkpoint(default_model_path(), ["map2"], episodes=6)
    b = evaluate_checkpoint(exported, ["map2"], episodes=6)
    assert b.rows[0] == a.rows[0]
    assert (b.variant, b.env_steps, b.train_map) == (a.variant, a.env_steps, a.train_map)


BLOCK_TORCH = """
import sys
class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name == "torch" or name.startswith("torch."):
            raise ImportError(f"torch is blocked: the runtime imported {name}")
sys.meta_path.insert(0, Blocker())
"""

TORCH_FREE = BLOCK_TORCH + """
import math, numpy as np, rclpy
from rclpy.parameter import Parameter
from curinav_ros.runtime import Navigator
from curinav_ros.cli.main import main
model, out, domain = sys.argv[1], sys.argv[2], int(sys.argv[3])
nav = Navigator.load(model)
ranges = np.full(360, 2.0)
action = nav.step(ranges, -math.pi, 2 * math.pi / 360, 0.12, 3.5, (0.0, 0.0, 0.0), (2.0, 1.0))
assert action in (0, 1, 2) and abs(sum(nav.last_probs) - 1) < 1e-5
assert main(["evaluate", "--model", model, "--maps", "map1", "--episodes", "2", "--out", out]) == 0
from curinav_ros.ros.policy_node import PolicyNode
context = rclpy.Context()
rclpy.init(context=context, domain_id=domain)
node = PolicyNode(context=context, parameter_overrides=[Parameter("model", value=model)])
assert type(node.policy).__name__ == "OnnxPolicy"
node.destroy_node()
rclpy.try_shutdown(context=context)
assert not any(m == "torch" or m.startswith("torch.") for m in sys.modules)
print("torch-free")
"""


def test_the_runtime_path_never_imports_torch(exported: Path, tmp_path: Path) -> None:
    """Navigator, curinav evaluate and policy_node model:=x.onnx, with torch unimportable."""
    env_check = subprocess.run([sys.executable, "-c", BLOCK_TORCH + "import torch"], capture_output=True)
    assert env_check.returncode != 0 and b"torch is blocked" in env_check.stderr  # the blocker blocks
    done = subprocess.run(
        [sys.executable, "-c", TORCH_FREE, str(exported), str(tmp_path), str(ros_domain(1))],
        capture_output=True, text=True, timeout=300, env={**_env(), "ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"},
    )  # fmt: skip
    assert done.returncode == 0 and "torch-free" in done.stdout, done.stderr[-3000:]
    assert (tmp_path / "generalist_eval.json").is_file()


def _env() -> dict[str, str]:
    import os

    return dict(os.environ)


def _with_metadata(src: Path, dst: Path, **changes: str) -> Path:
    graph = onnx.load(str(src))
    for p in graph.metadata_props:
        if p.key in changes:
            p.value = changes[p.key]
    onnx.save(graph, str(dst))
    return dst


def bad_files(exported: Path, tmp: Path) -> dict[str, tuple[Path, str]]:
    sim = json.loads({p.key: p.value for p in onnx.load(str(exported)).metadata_props}["sim_config"])
    sim["laser"]["num_beams"] = 90
    sectors = sim["observation"].get("visit_sectors", 0)  # the visit memory's inputs, if any
    truncated = tmp / "truncated.onnx"
    truncated.write_bytes(exported.read_bytes()[: exported.stat().st_size // 2])
    renamed = tmp / "checkpoint.onnx"
    renamed.write_bytes(default_model_path().read_bytes())
    return {
        "metadata disagrees": (
            _with_metadata(exported, tmp / "beams.onnx", num_beams="90"),
            "observation contract mismatch: num_beams = 90 but its sim_config gives 72",
        ),
        "graph disagrees": (
            _with_metadata(exported, tmp / "graph.onnx", sim_config=json.dumps(sim), num_beams="90",
                           obs_size=str(observation_size(90, sectors))),  # fmt: skip
            f"the graph reads {observation_size(72, sectors)} values, the contract's 90 beams",
        ),
        "truncated": (truncated, "not a readable ONNX model (truncated or corrupt"),
        "torch checkpoint": (renamed, "a torch checkpoint (zip archive) named .onnx"),
        "foreign onnx": (
            _with_metadata(exported, tmp / "foreign.onnx", curinav_format="other"),
            "not a curinav policy export",
        ),
    }


@pytest.mark.parametrize(
    "case", ["metadata disagrees", "graph disagrees", "truncated", "torch checkpoint", "foreign onnx"]
)
def test_a_bad_model_file_is_one_clear_error(exported, tmp_path, capsys, case) -> None:
    path, message = bad_files(exported, tmp_path)[case]
    with pytest.raises(ModelError) as err:
        Navigator.load(path)
    assert str(path) in str(err.value) and message in str(err.value), err.value
    assert main(["evaluate", "--model", str(path), "--maps", "map1", "--episodes", "1"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and message in lines[0], lines


def test_export_to_pt_writes_the_policy_weights_alone(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """`-o FILE.pt`: a training checkpoint (ICM, optimizer statistics) becomes the policy's weights,
    config and counters; it acts as the source does. A name that is neither .pt nor .onnx, or the
    source itself, is one clear error."""
    from curinav_ros.learning.train.shared import SharedAdam
    from curinav_ros.model.checkpoint import build_models, load_checkpoint, save_checkpoint
    from curinav_ros.model.networks import ICM
    from curinav_ros.model.specs import model_specs

    data = load_checkpoint(default_model_path())
    actor_critic, _ = build_models(data)
    config = data["train_config_obj"]
    _, icm_spec = model_specs(config)
    assert icm_spec is not None  # the generalist's config trains with the ICM
    full = tmp_path / "best.pt"
    optim = SharedAdam(actor_critic.parameters(), lr=1e-4, betas=(0.9, 0.999), eps=1e-8)
    counters = {**data["counters"], "env_steps": 1234}
    save_checkpoint(full, actor_critic=actor_critic, icm=ICM(icm_spec), config=config, counters=counters,
                    optim_ac=optim.state_dict())  # fmt: skip
    out = tmp_path / "policy.pt"
    assert main(["export", str(full), "-o", str(out)]) == 0
    assert "1,234 env steps, without ICM and optimizer state" in capsys.readouterr().out
    raw = torch.load(out, weights_only=True)
    assert raw["icm"] is None and raw["optim_actor_critic"] is None and raw["optim_icm"] is None
    assert raw["counters"]["env_steps"] == 1234 and out.stat().st_size < full.stat().st_size
    slim, source = Policy.load(out), Policy.load(full)
    obs = np.random.default_rng(0).uniform(0, 1, (20, slim.obs_size)).astype(np.float32)
    assert [slim.act(o) for o in obs] == [source.act(o) for o in obs]
    for bad in (tmp_path / "policy.bin", full):
        assert main(["export", str(full), "-o", str(bad)]) == 2
        assert str(bad) in capsys.readouterr().err
