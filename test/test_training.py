"""End-to-end trainer runs on a small open map: learning, checkpoints, resume.
Small budgets; no timing assertions. Stopping a run (signals, dead children):
test_shutdown.py."""

import csv
import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from curinav_ros.cli.main import main
from curinav_ros.core.config import ConfigError, SimConfig, read_yaml
from curinav_ros.learning.eval.evaluation import evaluate, generate_episodes
from curinav_ros.learning.train.shared import build_shared
from curinav_ros.learning.train.trainer import PROGRESS_FIELDS, Trainer, TrainingError
from curinav_ros.model.checkpoint import build_models, load_checkpoint
from curinav_ros.model.config import TrainConfig
from curinav_ros.model.networks import ActorCritic, NetworkSpec
from curinav_ros.resources import config_dir
from curinav_ros.runtime.torch_policy import Policy


def write_box_map(folder: Path, size_px: int = 120, res: float = 0.02) -> Path:
    """An open square room (2.4 m inside at 0.02 m/px) with a 2-cell wall."""
    img = np.full((size_px, size_px), 254, np.uint8)
    img[:2], img[-2:], img[:, :2], img[:, -2:] = 0, 0, 0, 0
    (folder / "box.pgm").write_bytes(f"P5\n{size_px} {size_px}\n255\n".encode() + img.tobytes())
    yaml = folder / "box.yaml"
    yaml.write_text(
        "image: box.pgm\nresolution: 0.02\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    return yaml


def small_config(map_path: Path, steps: int, **run) -> TrainConfig:
    cfg = TrainConfig()
    return replace(
        cfg,
        a3c=replace(cfg.a3c, lr=1e-3, rollout_steps=20),
        icm=replace(cfg.icm, lr=1e-3, intrinsic_clip=0.02),  # as config/train/icm_entropy_fast.yaml
        run=replace(
            cfg.run,
            **{
                "map": str(map_path),
                "workers": 2,
                "robots_per_worker": 8,
                "total_env_steps": steps,
                "eval_interval_s": 3600.0,
                "checkpoint_interval_s": 3600.0,
                "seed": 3,
                **run,
            },
        ),
    )


@pytest.fixture(scope="module")
def box(tmp_path_factory) -> Path:
    return write_box_map(tmp_path_factory.mktemp("box"))


FINAL_WEIGHTS: dict[str, torch.Tensor] = {}  # the trained model as it was in memory at the end


@pytest.fixture(scope="module")
def trained(box, tmp_path_factory):
    """One short run shared by the tests below."""
    out = tmp_path_factory.mktemp("run")
    cfg = small_config(box, steps=200_000, eval_interval_env_steps=20_000, eval_episodes=5)
    trainer = Trainer(cfg, out)
    assert trainer.run(progress=False) == 0
    FINAL_WEIGHTS.update({k: v.clone() for k, v in trainer.shared.actor_critic.state_dict().items()})
    return cfg, out


def test_training_improves_evaluated_reward(trained):
    cfg, out = trained
    episodes = generate_episodes(cfg.run.map, 40, seed=11, sim=cfg.sim)
    untrained = build_shared(cfg).actor_critic  # the run's initial weights (same seed)
    before = evaluate(untrained, cfg.run.map, episodes, cfg.sim).summary()
    model, _ = build_models(load_checkpoint(out / "checkpoint.pt"))
    after = evaluate(model, cfg.run.map, episodes, cfg.sim).summary()
    assert after["reward_mean"] > before["reward_mean"] + 1.0, (before, after)
    # nor merely learnt to drive straight on: it beats a policy that always goes forward
    forward = build_shared(cfg).actor_critic
    with torch.no_grad():
        forward.policy.weight.zero_()
        forward.policy.bias.copy_(torch.tensor([20.0, 0.0, 0.0]))  # action 0: forward
    straight = evaluate(forward, cfg.run.map, episodes, cfg.sim).summary()
    assert after["reward_mean"] > straight["reward_mean"] + 1.0, (straight, after)
    assert after["success_pct"] > straight["success_pct"], (straight, after)


def test_checkpoint_round_trip_gives_identical_actions(trained):
    """The saved policy acts exactly as the trained in-memory model on the same
    observations (greedy, LSTM state carried step to step)."""
    cfg, out = trained
    data = load_checkpoint(out / "checkpoint.pt")
    assert data["counters"]["env_steps"] >= 200_000
    assert data["counters"]["updates"] > 0
    in_memory = ActorCritic(NetworkSpec(use_lstm=cfg.network.use_lstm))
    in_memory.load_state_dict(FINAL_WEIGHTS)
    loaded = Policy.load(out / "checkpoint.pt")
    rng = np.random.default_rng(0)
    state = in_memory.initial_state(1)
    with torch.no_grad():
        for _ in range(200):
            obs = rng.random(75).astype(np.float32)
            logits, value, state = in_memory(torch.from_numpy(obs).unsqueeze(0), state)
            assert loaded.act(obs) == int(logits.argmax(dim=1))
            # the whole distribution and the value, not only the argmax (a short run's
            # policy may pick the same action for every one of these inputs)
            np.testing.assert_allclose(loaded.last_probs, torch.softmax(logits[0], 0).numpy(), rtol=1e-5)
            assert loaded.last_value == pytest.approx(float(value[0]), rel=1e-5, abs=1e-6)
    # weights_only loading: the file is plain tensors and primitives
    raw = torch.load(out / "checkpoint.pt", weights_only=True)
    assert raw["format"] == "curinav-checkpoint" and raw["optim_actor_critic"]["state"]


def test_run_directory_holds_what_the_readme_lists(trained):
    cfg, out = trained
    assert TrainConfig.from_yaml(out / "config.yaml") == cfg
    with (out / "progress.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows and list(rows[0]) == PROGRESS_FIELDS
    for row in rows:
        assert all(math.isfinite(float(row[k])) for k in ("env_steps", "updates", "success_ratio"))
        assert 0.0 <= float(row["spl"]) <= float(row["success_ratio"])
        for ratio in ("turn_ratio", "intrinsic_clip_ratio", "train_success_ratio"):
            assert 0.0 <= float(row[ratio]) <= 1.0 or math.isnan(float(row[ratio])), (ratio, row)
        length = float(row["train_episode_steps"])
        assert math.isnan(length) or 1.0 <= length <= cfg.sim.task.max_steps_train
    # the run learned to drive: not every action a turn in place
    assert 0.0 < float(rows[-1]["turn_ratio"]) < 1.0
    assert [int(r["env_steps"]) for r in rows] == sorted(int(r["env_steps"]) for r in rows)
    # paced by env steps (run.eval_interval_env_steps 20,000): each evaluation past another multiple
    passed = [int(r["env_steps"]) // cfg.run.eval_interval_env_steps for r in rows]
    assert passed[0] >= 1 and all(a < b for a, b in zip(passed, passed[1:], strict=False)), passed
    best = load_checkpoint(out / "best.pt")
    assert best["counters"]["best_success"] == max(float(r["success_ratio"]) for r in rows)
    log = (out / "run.log").read_text().splitlines()
    assert log[0].endswith("start 1: 0 env steps so far") and "budget reached" in log[-1]


def test_cli_flags_override_the_config_and_resume_keeps_them(box, tmp_path):
    out = tmp_path / "cli"
    argv = ["train", "--config", "icm_entropy_fast", "--workers", "1", "--robots-per-worker", "3",
            "--steps", "300", "--map", str(box), "--seed", "5", "--out", str(out), "--quiet"]  # fmt: skip
    assert main(argv) == 0
    cfg = TrainConfig.from_yaml(out / "config.yaml")
    assert (cfg.variant, cfg.run.workers, cfg.run.robots_per_worker) == ("icm_entropy_fast", 1, 3)
    assert (cfg.run.total_env_steps, cfg.run.map, cfg.run.seed) == (300, str(box), 5)
    first = load_checkpoint(out / "checkpoint.pt")["counters"]
    assert first["env_steps"] >= 300
    assert main(["train", "--out", str(out), "--resume", "--steps", str(first["env_steps"] + 300)]) == 0
    second = load_checkpoint(out / "checkpoint.pt")["counters"]
    assert second["starts"] == 2 and second["env_steps"] >= first["env_steps"] + 300
    assert TrainConfig.from_yaml(out / "config.yaml").run.robots_per_worker == 3  # its own config
    assert main(["train", "--out", str(out), "--resume", "--workers", "2"]) == 2  # settings are the run's


def test_a_new_run_refuses_a_directory_that_holds_a_run_unless_overwrite(box, tmp_path, capsys):
    out = tmp_path / "twice"
    argv = ["train", "--workers", "1", "--robots-per-worker", "2", "--steps", "200", "--map", str(box),
            "--seed", "4", "--max-wall-s", "600", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    # the start banner comes before training: what, where, how to stop and continue
    lines = capsys.readouterr().out.strip().splitlines()
    banner = "\n".join(lines[:5])
    assert lines[0].startswith(f"curinav train: icm_entropy_fast on {box}; 1 workers x 2 robots, seed 4")
    assert "budget 200 env steps, at most 600 s" in banner and f"run directory {out}" in banner
    assert f"curinav train --out {out} --resume" in banner
    assert "budget reached" in lines[-1]
    resumed = Trainer.resume(out, total_env_steps=400)
    resumed.counters["starts"] += 1  # as run() counts the new start before it prints the banner
    assert "done in 1 earlier starts" in resumed.start_banner()[1]
    kept = {name: (out / name).read_bytes() for name in ("checkpoint.pt", "config.yaml", "run.log")}
    assert main(argv) == 2  # the same command again, without --resume
    err = capsys.readouterr().err
    assert str(out) in err and "checkpoint.pt" in err
    assert "--resume" in err and "--out" in err and "--overwrite" in err
    assert {name: (out / name).read_bytes() for name in kept} == kept  # nothing touched
    # --overwrite starts over: a first start again, and none of the old run's lines in run.log
    (out / "progress.csv").write_text("env_steps\n1\n")  # an old row that must not survive
    assert main([*argv, "--overwrite", "--quiet"]) == 0
    assert load_checkpoint(out / "checkpoint.pt")["counters"]["starts"] == 1
    progress = out / "progress.csv"
    assert not progress.exists() or progress.read_text().split("\n")[:2] != ["env_steps", "1"]
    assert (out / "run.log").read_text().count("start 1:") == 1
    assert main(["train", "--out", str(out), "--resume", "--overwrite"]) == 2


def test_a_directory_with_run_files_but_no_checkpoint_is_refused_too(box, tmp_path, capsys):
    out = tmp_path / "killed"
    out.mkdir()
    (out / "config.yaml").write_text("variant: x\n")  # what a start killed before its checkpoint leaves
    assert main(["train", "--steps", "100", "--map", str(box), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "no checkpoint to resume" in err and "--overwrite" in err
    assert (out / "config.yaml").read_text() == "variant: x\n"


@pytest.mark.parametrize(
    "option, value", [("--steps", "0"), ("--steps", "-5"), ("--steps", "ten"), ("--max-wall-s", "-1"),
                      ("--max-wall-s", "nan")],
)  # fmt: skip
def test_train_refuses_a_budget_below_one_step(tmp_path, capsys, option, value):
    out = tmp_path / "none"
    with pytest.raises(SystemExit) as exit_:
        main(["train", option, value, "--out", str(out)])
    assert exit_.value.code == 2
    assert option in capsys.readouterr().err
    assert not out.exists()  # refused before a directory or a checkpoint is made


def test_eval_pacing_by_env_steps_is_off_by_default_and_refuses_a_negative_interval():
    assert TrainConfig().run.eval_interval_env_steps == 0  # the paper variants: by wall clock
    with pytest.raises(ConfigError, match="run.eval_interval_env_steps"):
        TrainConfig.from_dict({"run": {"eval_interval_env_steps": -1}}).validate()


def test_a_config_with_a_budget_below_one_step_is_refused(tmp_path):
    path = tmp_path / "zero.yaml"
    path.write_text("run:\n  total_env_steps: 0\n")
    with pytest.raises(ConfigError, match="run.total_env_steps"):
        TrainConfig.from_yaml(path)
    with pytest.raises(TrainingError, match="at least 1"):
        Trainer(TrainConfig(), tmp_path / "run", total_env_steps=-5)


def test_a_key_given_twice_is_refused_with_its_file_and_line(tmp_path):
    """Plain YAML keeps the last of two equal keys; a stray line would change a run unseen."""
    path = tmp_path / "twice.yaml"
    path.write_text("variant: a\na3c:\n  lr: 1.0e-3\n  gamma: 0.99\n  lr: 5.0e-4\n")
    twice = r"twice.yaml: not valid YAML: key 'lr' is given twice(.|\n)*line 5"
    with pytest.raises(ConfigError, match=twice):
        TrainConfig.from_yaml(path)
    path.write_text("variant: a\na3c:\n  lr: 1.0e-3\nicm:\n  lr: 1.0e-3\n")  # one per mapping
    assert TrainConfig.from_yaml(path).variant == "a"
    for shipped in sorted((config_dir() / "train").glob("*.yaml")):
        TrainConfig.from_yaml(shipped)  # none of the bundled configs repeats a key
    merged = tmp_path / "merged.yaml"  # a merge key's values may be overridden: not a repeat
    merged.write_text("a: &x {lr: 1.0e-3, gamma: 0.9}\nb:\n  <<: *x\n  lr: 5.0e-4\n")
    assert read_yaml(merged)["b"] == {"lr": 5.0e-4, "gamma": 0.9}


PAPER_VARIANTS = {  # name: (entropy beta, ICM on, LSTM on), SPEC.md "Variants"
    "a3c_minus": (0.0, False, True),
    "entropy": (0.01, False, True),
    "icm": (0.0, True, True),
    "icm_entropy": (0.01, True, True),
    "a3c_minus_nolstm": (0.0, False, False),
    "entropy_nolstm": (0.01, False, False),
    "icm_nolstm": (0.0, True, False),
    "icm_entropy_nolstm": (0.01, True, False),
}


def test_every_bundled_config_loads():
    names = sorted(p.stem for p in (config_dir() / "train").glob("*.yaml"))
    assert set(PAPER_VARIANTS) <= set(names)
    for name in names:
        TrainConfig.from_yaml(config_dir() / "train" / f"{name}.yaml")


@pytest.mark.parametrize("variant", sorted(PAPER_VARIANTS))
def test_paper_variants_hold_the_values_of_spec(variant):
    """Each number typed in from SPEC.md, not read from the code's defaults."""
    cfg = TrainConfig.from_yaml(config_dir() / "train" / f"{variant}.yaml")
    beta, icm_on, lstm_on = PAPER_VARIANTS[variant]
    assert cfg.variant == variant
    assert (cfg.a3c.beta, cfg.icm.enabled, cfg.network.use_lstm) == (beta, icm_on, lstm_on)
    a = cfg.a3c
    assert (a.lr, tuple(a.betas), a.eps, a.rollout_steps, a.gamma) == (1e-4, (0.9, 0.999), 1e-8, 50, 0.99)
    assert (a.value_coef, a.grad_clip, a.gae_lambda) == (0.5, 40.0, 1.0)
    i = cfg.icm
    assert (i.lambda_f, i.intrinsic_clip, i.lambda_i, i.lr) == (0.2, 0.045, 1.0, 1e-4)
    assert cfg.run.robots_per_worker == 1 and cfg.network.laser_gain == 1.0
    s = cfg.sim
    assert (s.robot.radius, s.robot.forward_step, s.robot.turn_step_deg) == (0.10, 0.06, 8.0)
    assert (s.laser.num_beams, s.laser.fov_deg, s.laser.max_range) == (72, 180.0, 7.0)
    r = s.reward
    assert (r.r_reach, r.r_collision, r.r_position, r.lambda_g, r.lambda_p) == (1.0, -5.0, -0.05, 0.15, 1.0)
    assert r.lambda_w == pytest.approx(1 / (200 * math.pi), rel=1e-12)
    t = s.task
    assert (t.goal_radius, t.max_steps_train, t.max_steps_eval) == (0.20, 7000, 400)


OLD_FIELDS = [f for f in PROGRESS_FIELDS[:11] if f != "spl"]  # progress.csv's columns before SPL


@pytest.fixture(scope="module")
def resumed(trained, tmp_path_factory):
    """The trained run resumed for 10,000 more env steps, in a copy whose progress.csv has
    the columns of a version before SPL and whose checkpoint's config drops both
    learning rates to x 0.25 at any validation success (the trained policy has some)."""
    import shutil

    cfg, out = trained
    run = tmp_path_factory.mktemp("resumed") / "run"
    shutil.copytree(out, run)
    with (run / "progress.csv").open(newline="") as f:
        old_rows = list(csv.DictReader(f))
    (run / "progress.csv").write_text(
        ",".join(OLD_FIELDS) + "\n" + "".join(",".join(r[k] for k in OLD_FIELDS) + "\n" for r in old_rows)
    )
    raw = torch.load(run / "checkpoint.pt", weights_only=True)
    raw["train_config"]["a3c"].update(lr_drop_at_success=1e-6, lr_drop_factor=0.25)
    raw["train_config"]["run"]["eval_interval_env_steps"] = 2_000
    torch.save(raw, run / "checkpoint.pt")
    first = load_checkpoint(run / "checkpoint.pt")
    t = Trainer.resume(run, total_env_steps=first["counters"]["env_steps"] + 10_000)
    loaded = {
        "updates": t.shared.total("updates"),
        "adam_step": t.shared.optim_ac.state[next(t.shared.actor_critic.parameters())]["step"].item(),
        "lr_scale": float(t.shared.lr_scale[0]),
    }
    assert t.run(progress=False) == 0
    return first, loaded, old_rows, run


def test_resume_continues_counters_and_optimizer(resumed):
    first, loaded, _, run = resumed
    step_before = first["optim_actor_critic"]["state"][0]["step"].item()
    assert loaded["updates"] == first["counters"]["updates"] and loaded["adam_step"] == step_before
    second = load_checkpoint(run / "checkpoint.pt")
    assert second["counters"]["env_steps"] >= first["counters"]["env_steps"] + 10_000
    assert second["counters"]["updates"] > first["counters"]["updates"]
    assert second["counters"]["starts"] == first["counters"]["starts"] + 1
    assert second["optim_actor_critic"]["state"][0]["step"].item() > step_before


def test_sim_config_round_trips_through_checkpoint(trained):
    cfg, out = trained
    data = load_checkpoint(out / "checkpoint.pt")
    assert data["train_config_obj"].sim == cfg.sim == SimConfig()


def test_workers_anneal_both_learning_rates_by_the_global_env_steps(box):
    from curinav_ros.learning.train.worker import Worker

    cfg = small_config(box, steps=10**6, workers=1, robots_per_worker=2)
    cfg = replace(cfg, a3c=replace(cfg.a3c, lr_anneal_env_steps=1000, lr_final_fraction=0.1))
    shared = build_shared(cfg)
    shared.set_carried(env_steps=500)  # as if resumed halfway through the decay
    worker = Worker(0, cfg, shared, seed=1)
    worker.train_once()
    assert shared.optim_ac.param_groups[0]["lr"] == pytest.approx(cfg.a3c.lr * 0.55)
    assert shared.optim_icm.param_groups[0]["lr"] == pytest.approx(cfg.icm.lr * 0.55)
    shared.set_carried(env_steps=10**6)
    worker.train_once()
    assert shared.optim_ac.param_groups[0]["lr"] == pytest.approx(cfg.a3c.lr * 0.1)


def test_workers_follow_the_coordinators_learning_rate_drop(box):
    from curinav_ros.learning.train.worker import Worker

    cfg = small_config(box, steps=10**6, workers=1, robots_per_worker=2)
    shared = build_shared(cfg)
    worker = Worker(0, cfg, shared, seed=1)
    worker.train_once()
    assert shared.optim_ac.param_groups[0]["lr"] == pytest.approx(cfg.a3c.lr)
    shared.lr_scale[0] = 0.3
    worker.train_once()
    assert shared.optim_ac.param_groups[0]["lr"] == pytest.approx(cfg.a3c.lr * 0.3)
    assert shared.optim_icm.param_groups[0]["lr"] == pytest.approx(cfg.icm.lr * 0.3)


def test_validation_success_drops_the_learning_rates_once_and_resume_keeps_it(trained, resumed, tmp_path):
    cfg, _ = trained
    first, loaded, old_rows, out = resumed
    assert first["counters"]["lr_scale"] == 1.0 and loaded["lr_scale"] == 1.0  # no drop before
    with (out / "progress.csv").open(newline="") as f:
        new_rows = list(csv.DictReader(f))[len(old_rows) :]  # evaluations of the resumed start
    assert max(float(r["success_ratio"]) for r in new_rows) > 0, "no success, so no drop to test"
    log = (out / "run.log").read_text()
    assert log.count("learning rates x 0.25") == 1
    assert load_checkpoint(out / "checkpoint.pt")["counters"]["lr_scale"] == 0.25
    again = Trainer.resume(out)
    assert float(again.shared.lr_scale[0]) == 0.25
    fresh = Trainer(again.config, tmp_path / "other")
    assert float(fresh.shared.lr_scale[0]) == 1.0


def test_resumed_run_keeps_the_columns_its_progress_file_started_with(resumed):
    """A run started by a version with fewer progress.csv columns resumes with
    rows that still match its header."""
    _, _, old_rows, out = resumed
    lines = (out / "progress.csv").read_text().splitlines()
    assert lines[0] == ",".join(OLD_FIELDS)
    assert len(lines) > len(old_rows) + 1
    assert all(len(line.split(",")) == len(OLD_FIELDS) for line in lines)


def write_small_yaml(folder: Path, box: Path) -> Path:
    """small_config as a YAML file for the CLI: 2 x 4 robots, evaluation every 3,000 env steps."""
    cfg = small_config(box, steps=10**6, robots_per_worker=4, eval_interval_env_steps=3_000, eval_episodes=4)
    path = folder / "small.yaml"
    path.write_text(yaml.safe_dump(json.loads(json.dumps(cfg.to_dict()))))
    return path


def test_tensorboard_scalars_read_back_with_tensorboards_reader(box, tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out = tmp_path / "run"
    code = main(
        [
            "train",
            "--config",
            str(write_small_yaml(tmp_path, box)),
            "--out",
            str(out),
            "--steps",
            "15000",
            "--tensorboard",
            "--quiet",
        ]
    )
    assert code == 0
    events = EventAccumulator(str(out / "tb"))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    expected = {f"progress/{f}" for f in PROGRESS_FIELDS if f != "env_steps"}
    expected |= {"loss/policy", "loss/value", "loss/icm_inverse", "loss/icm_forward"}
    assert expected <= tags, expected - tags
    with (out / "progress.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    success = events.Scalars("progress/success_ratio")
    assert [e.step for e in success] == [int(r["env_steps"]) for r in rows]
    assert [e.value for e in success] == pytest.approx([float(r["success_ratio"]) for r in rows])
    assert all(math.isfinite(e.value) and e.value > 0 for e in events.Scalars("loss/icm_inverse"))


def test_tensorboard_flag_on_resume_is_refused(box, tmp_path, capsys):
    code = main(["train", "--out", str(tmp_path / "none"), "--resume", "--tensorboard"])
    assert code != 0
    assert "--tensorboard" in capsys.readouterr().err
