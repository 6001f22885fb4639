"""``OnnxPolicy``: a ``curinav export --onnx`` model run by onnxruntime, without torch.

The same interface as the torch ``runtime.torch_policy.Policy`` (``act``, ``reset``,
``last_probs``, ``last_value``, ``sim_config``; the batch methods of the
evaluators), so ``Navigator``, policy_node and ``curinav evaluate`` take either.
Needs numpy and onnxruntime only (the ``[onnx]`` extra).

A model file is untrusted input: it must be an ONNX graph with this package's
metadata (format and version), an observation contract whose fields agree with
each other and with the graph's input and output shapes. Anything else is one
``ModelError`` naming the file and the mismatch.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from curinav_ros.core.config import GOAL_ENCODINGS, ConfigError, SimConfig
from curinav_ros.core.observation import observation_size
from curinav_ros.runtime.errors import ModelError

FORMAT = "curinav-onnx-policy"
VERSION = 1
ZIP_MAGIC = b"PK\x03\x04"  # torch.save writes a zip archive

OnnxState = tuple[np.ndarray, np.ndarray] | None


def contract_metadata(sim: SimConfig, num_actions: int, lstm_cells: int) -> dict[str, str]:
    """The observation contract as ONNX metadata (string values): the simulator config
    whole, and the fields the runtime checks spelled out."""
    laser, robot = sim.laser, sim.robot
    return {
        "sim_config": json.dumps(sim.to_dict(), sort_keys=True),
        "obs_size": str(observation_size(laser.num_beams, sim.observation.visit_sectors)),
        "num_beams": str(laser.num_beams),
        "fov_deg": repr(float(laser.fov_deg)),
        "max_range": repr(float(laser.max_range)),
        "goal_encoding": sim.observation.goal_encoding,
        "goal_distance_scale": repr(float(sim.observation.goal_distance_scale)),
        "forward_step": repr(float(robot.forward_step)),
        "turn_step_deg": repr(float(robot.turn_step_deg)),
        "goal_radius": repr(float(sim.task.goal_radius)),
        "num_actions": str(num_actions),
        "lstm_cells": str(lstm_cells),
    }


def _dim(shape: list[Any], where: str, path: Path) -> int:
    if len(shape) != 2 or not isinstance(shape[1], int):
        raise ModelError(f"{path}: {where} has shape {shape}, expected (batch, n)")
    return int(shape[1])


def read_contract(path: Path, meta: dict[str, str]) -> tuple[SimConfig, int, int]:
    """(sim config, actions, LSTM cells) from the metadata; ModelError for a missing,
    malformed or self-contradicting contract."""
    if meta.get("curinav_format") != FORMAT:
        raise ModelError(
            f"{path}: an ONNX model, but not a curinav policy export (no '{FORMAT}' metadata; "
            "export one with `curinav export MODEL --onnx -o FILE`)"
        )
    if meta.get("curinav_version") != str(VERSION):
        raise ModelError(
            f"{path}: curinav ONNX format version {meta.get('curinav_version')!r}, "
            f"this curinav reads {VERSION}"
        )
    missing = [k for k in contract_metadata(SimConfig(), 3, 0) if k not in meta]
    if missing:
        raise ModelError(f"{path}: the observation contract lacks {', '.join(missing)}")
    try:
        sim = SimConfig.from_dict(json.loads(meta["sim_config"]), f"{path}: sim_config")
        actions, cells = int(meta["num_actions"]), int(meta["lstm_cells"])
    except (ValueError, ConfigError) as exc:
        raise ModelError(f"{path}: unreadable observation contract: {exc}") from None
    if sim.observation.goal_encoding not in GOAL_ENCODINGS:
        encoding = sim.observation.goal_encoding
        raise ModelError(f"{path}: goal_encoding {encoding!r} is not one of {GOAL_ENCODINGS}")
    # every spelled-out field must say what the simulator config says
    expected = contract_metadata(sim, actions, cells)
    for key, want in expected.items():
        got = meta[key]
        same = got == want
        if not same and key not in ("sim_config", "goal_encoding", "num_actions", "lstm_cells", "obs_size"):
            try:
                same = math.isclose(float(got), float(want), rel_tol=0, abs_tol=1e-12)
            except ValueError:
                same = False
        if not same and key != "sim_config":
            raise ModelError(
                f"{path}: observation contract mismatch: {key} = {got} but its sim_config gives {want}"
            )
    return sim, actions, cells


class OnnxPolicy:
    """A greedy policy from an ONNX export; holds the LSTM state between ``act`` calls."""

    def __init__(self, session: Any, sim_config: SimConfig, num_actions: int, lstm_cells: int,
                 source: str = "", metadata: dict[str, str] | None = None) -> None:  # fmt: skip
        self.session = session
        self.sim_config = sim_config
        self.num_actions = num_actions
        self.lstm_cells = lstm_cells
        self.source = source
        self.metadata = dict(metadata or {})
        self._outputs = ["logits", "value"] + (["h_out", "c_out"] if lstm_cells else [])
        self._state: OnnxState = self.initial_batch_state(1)
        self.last_probs = np.zeros(num_actions, dtype=np.float32)
        self.last_value = 0.0

    @classmethod
    def load(cls, path: str | Path, threads: int = 1) -> OnnxPolicy:
        """Read and check ``path``; ``threads``: onnxruntime's intra-op threads (the network is
        tiny: one thread decides fastest for one robot)."""
        path = Path(path)
        if path.is_dir() or not path.is_file():
            raise ModelError(f"{path}: no such ONNX model file")
        with path.open("rb") as f:
            head = f.read(4)
        if head == ZIP_MAGIC:
            raise ModelError(
                f"{path}: a torch checkpoint (zip archive) named .onnx, not an ONNX model; give it a .pt "
                "name, or export it with `curinav export MODEL --onnx -o FILE`"
            )
        try:
            import onnxruntime as ort
        except ImportError:
            raise ModelError(
                f"{path}: an ONNX model needs onnxruntime (pip install onnxruntime, or the [onnx] extra)"
            ) from None
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        options.log_severity_level = 3  # its own warnings are not for the user
        try:
            session = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
        except Exception as exc:  # noqa: BLE001 - any parser failure means an unusable file
            reason = str(exc).strip().splitlines()[0][:160] if str(exc).strip() else type(exc).__name__
            raise ModelError(f"{path}: not a readable ONNX model (truncated or corrupt: {reason})") from None
        meta = dict(session.get_modelmeta().custom_metadata_map)
        sim, actions, cells = read_contract(path, meta)
        inputs = {i.name: i.shape for i in session.get_inputs()}
        outputs = {o.name: o.shape for o in session.get_outputs()}
        want_in = ["obs"] + (["h", "c"] if cells else [])
        want_out = ["logits", "value"] + (["h_out", "c_out"] if cells else [])
        if sorted(inputs) != sorted(want_in) or not set(want_out) <= set(outputs):
            raise ModelError(
                f"{path}: graph inputs {sorted(inputs)} / outputs {sorted(outputs)} do not match the "
                f"contract (inputs {want_in}, outputs {want_out} for lstm_cells {cells})"
            )
        n_obs = _dim(inputs["obs"], "input 'obs'", path)
        visits = sim.observation.visit_sectors
        if n_obs != observation_size(sim.laser.num_beams, visits):
            raise ModelError(
                f"{path}: observation contract mismatch: the graph reads {n_obs} values, the contract's "
                f"{sim.laser.num_beams} beams + {visits} visit values + 3 goal features make "
                f"{observation_size(sim.laser.num_beams, visits)}"
            )
        for name in want_in[1:]:
            if _dim(inputs[name], f"input '{name}'", path) != cells:
                raise ModelError(f"{path}: input '{name}' has {inputs[name][1]} cells, the contract {cells}")
        if _dim(outputs["logits"], "output 'logits'", path) != actions:
            n = outputs["logits"][1]
            raise ModelError(f"{path}: output 'logits' has {n} actions, the contract {actions}")
        return cls(session, sim, actions, cells, str(path), meta)

    @property
    def num_beams(self) -> int:
        return self.sim_config.laser.num_beams

    @property
    def obs_size(self) -> int:
        return observation_size(self.num_beams, self.sim_config.observation.visit_sectors)

    def reset(self) -> None:
        self._state = self.initial_batch_state(1)

    def act(self, obs: np.ndarray) -> int:
        """Greedy action (0 forward, 1 left, 2 right) for one observation."""
        obs = np.asarray(obs, dtype=np.float32)
        if obs.shape != (self.obs_size,):
            raise ValueError(f"observation has shape {obs.shape}, the model needs ({self.obs_size},)")
        logits, value, self._state = self.forward_batch(obs[None], self._state)
        z = logits[0] - logits[0].max()
        e = np.exp(z)
        self.last_probs = (e / e.sum()).astype(np.float32)
        self.last_value = float(value[0])
        return int(np.argmax(logits[0]))

    # -- many robots at once (the evaluators) ------------------------------------------
    def initial_batch_state(self, batch: int) -> OnnxState:
        if not self.lstm_cells:
            return None
        return np.zeros((batch, self.lstm_cells), np.float32), np.zeros((batch, self.lstm_cells), np.float32)

    def forward_batch(self, obs: np.ndarray, state: OnnxState) -> tuple[np.ndarray, np.ndarray, OnnxState]:
        feed = {"obs": np.ascontiguousarray(obs, dtype=np.float32)}
        if self.lstm_cells:
            assert state is not None
            feed["h"], feed["c"] = state
        out = self.session.run(self._outputs, feed)
        return out[0], out[1], ((out[2], out[3]) if self.lstm_cells else None)

    def select_state(self, state: OnnxState, rows: np.ndarray) -> OnnxState:
        return None if state is None else (state[0][rows], state[1][rows])

    def assign_state(self, state: OnnxState, rows: np.ndarray, sub: OnnxState) -> None:
        if state is not None and sub is not None:
            state[0][rows], state[1][rows] = sub
