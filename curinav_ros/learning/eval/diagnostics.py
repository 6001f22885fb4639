"""Why a training run stalls: activation statistics of an actor-critic on start states.

A stalled A3C+ICM run (seed 4 of map1, commit 13d319a) had saturated LSTM gates:
the LSTM output h was the same for every input (std over 512 map1 start states
1.5e-7, healthy runs ~0.3), so the policy and value ignored the laser and no
gradient reached the trunk. ``diagnose`` measures this from a checkpoint:

* per trunk layer (conv1, conv2, fc1, fc2 pre-activations, and feature_norm's
  output if present): mean, fraction below ``ELU_SATURATED_BELOW`` and the spread
  over states (std over states, averaged over units);
* the LSTM: std of h over states after one step from the zero state, and the
  fraction of gate pre-activations with |x| > ``GATE_SATURATED_ABOVE`` per gate;
* the heads: std over states of the value and of p(forward), and p(forward) by
  front-clearance band during a short stochastic rollout (does the policy use the
  laser?).

Activations come from forward hooks on the model's modules, so the numbers are
those of ``ActorCritic.embed`` / ``forward`` exactly as in training (input
normalization, laser gain, feature_norm). No rclpy.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from curinav_ros.core.config import SimConfig
from curinav_ros.core.maps import OccupancyMap
from curinav_ros.core.observation import observation_size
from curinav_ros.core.sim import NavSim
from curinav_ros.core.world import FORWARD
from curinav_ros.model.networks import ActorCritic, step_inference

# An ELU pre-activation below -3 gives an output within exp(-3) = 0.05 of its floor
# -1 and a gradient below 0.05: the unit is (nearly) off for that input.
ELU_SATURATED_BELOW = -3.0
# sigmoid(5) = 0.993 and tanh'(5) = 1.8e-4: a gate pre-activation beyond +-5 is
# pinned to 0 or 1 and passes almost no gradient.
GATE_SATURATED_ABOVE = 5.0
# The LSTM is "saturated" when h varies less than this over the start states.
# Measured on map1 (512 start states): 1.5e-7 in the stalled seed-4 run, 0.28-0.31
# in healthy runs (the bundled policy: 0.295), an untrained one (PyTorch init, seed 0)
# 0.035. 1e-3 is over 30x below any of those and 4 orders above the stalled run.
H_STD_SATURATED_BELOW = 1e-3

# PyTorch's LSTMCell stacks its gates as (input, forget, cell, output) in weight_ih/weight_hh.
LSTM_GATES = ("input", "forget", "cell", "output")
TRUNK_LAYERS = ("conv1", "conv2", "fc1", "fc2", "feature_norm")


@dataclass(frozen=True)
class DiagnoseConfig:
    states: int = 512  # start states drawn with the task's episode sampler (= robots of the rollout)
    seed: int = 12345  # seeds robot i's sampler with seed + i, and the rollout's action draws
    # Step cap of the simulator's episodes (None: the checkpoint's task.max_steps_train).
    max_steps: int | None = None
    rollout_steps: int = 300  # stochastic rollout for p(forward) by front clearance
    # Front clearance = min range over the middle beams: this fraction of the beams
    # around the centre (72 beams over 180 deg: 12 beams = beams 30:42, +-15 deg).
    front_beam_fraction: float = 1.0 / 6.0
    # Front-clearance band edges (m); the last band is open (> its edge).
    clearance_bands: tuple[float, ...] = (0.0, 0.15, 0.3, 0.5, 1.0, 2.0)

    def check(self) -> None:
        problems = [
            (self.states >= 2, "states", self.states, "an integer >= 2"),
            (self.rollout_steps >= 0, "rollout_steps", self.rollout_steps, ">= 0"),
            (
                0.0 < self.front_beam_fraction <= 1.0,
                "front_beam_fraction", self.front_beam_fraction, "in (0, 1]",
            ),
            (
                len(self.clearance_bands) >= 1 and list(self.clearance_bands) == sorted(self.clearance_bands),
                "clearance_bands", self.clearance_bands, "ascending",
            ),
        ]
        for ok, name, value, need in problems:
            if not ok:
                raise ValueError(f"diagnose: {name} must be {need}, got {value!r}")


@dataclass
class LayerStats:
    name: str
    mean: float  # mean pre-activation over states and units
    saturated: float  # fraction of pre-activations below ELU_SATURATED_BELOW
    spread: float  # std over states, averaged over units


@dataclass
class ClearanceBand:
    label: str
    lo: float
    hi: float  # math.inf for the last band
    steps: int  # robot-steps of the rollout in this band
    p_forward: float  # mean p(forward) over them (nan if none)


@dataclass
class Diagnosis:
    map: str
    states: int
    layers: list[LayerStats]
    lstm_h_std: float | None  # None: the network has no LSTM
    gate_saturation: dict[str, float]  # gate -> fraction of |pre-activation| > GATE_SATURATED_ABOVE
    value_std: float
    p_forward_mean: float
    p_forward_std: float
    bands: list[ClearanceBand]
    saturated: bool
    verdict: str
    thresholds: dict[str, float] = field(
        default_factory=lambda: {
            "elu_saturated_below": ELU_SATURATED_BELOW,
            "gate_saturated_above": GATE_SATURATED_ABOVE,
            "h_std_saturated_below": H_STD_SATURATED_BELOW,
        }
    )

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        for band in d["bands"]:  # JSON has no infinity
            band["hi"] = None if math.isinf(band["hi"]) else band["hi"]
            band["p_forward"] = None if math.isnan(band["p_forward"]) else band["p_forward"]
        return d

    def table(self) -> str:
        """A short plain-text report: trunk layers, LSTM, heads, clearance bands, verdict."""
        lines = [f"diagnose: {self.states} start states of {self.map}", ""]
        lines.append(f"{'layer':<13} {'mean':>9} {'sat<-3':>8} {'spread':>9}")
        for s in self.layers:
            lines.append(f"{s.name:<13} {s.mean:>9.3f} {s.saturated:>8.1%} {s.spread:>9.3g}")
        lines.append("")
        if self.lstm_h_std is None:
            lines.append("lstm: none")
        else:
            gates = "  ".join(f"{g} {f:.1%}" for g, f in self.gate_saturation.items())
            lines.append(f"lstm h std over states: {self.lstm_h_std:.3g}")
            lines.append(f"gates |x|>{GATE_SATURATED_ABOVE:g}: {gates}")
        lines.append(f"value std over states: {self.value_std:.3g}")
        lines.append(f"p(forward) over states: mean {self.p_forward_mean:.3f}, std {self.p_forward_std:.3g}")
        if self.bands:
            lines.append("")
            lines.append(f"{'front clearance':<16} {'steps':>7} {'p(forward)':>11}")
            for b in self.bands:
                p = "-" if math.isnan(b.p_forward) else f"{b.p_forward:.3f}"
                lines.append(f"{b.label:<16} {b.steps:>7} {p:>11}")
        lines.append("")
        lines.append(f"verdict: {self.verdict}")
        if self.saturated:
            lines.append("(the policy and value ignore the laser and get no gradient; "
                         "train with network.feature_norm: true)")
        return "\n".join(lines)


def _hooked_forward(
    model: ActorCritic, obs: torch.Tensor
) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor, torch.Tensor | None]:
    """One forward step from the zero state, with the trunk layers' outputs and the
    LSTM's input captured by forward hooks; returns (layer outputs, logits, value, lstm input)."""
    captured: dict[str, torch.Tensor] = {}
    handles = []
    for name in TRUNK_LAYERS:
        module = getattr(model, name, None)
        if module is not None:
            handles.append(module.register_forward_hook(
                lambda _m, _inp, out, name=name: captured.__setitem__(name, out.detach())
            ))
    if model.spec.use_lstm:
        handles.append(model.lstm.register_forward_hook(
            lambda _m, inp, _out: captured.__setitem__("lstm_input", inp[0].detach())
        ))
    try:
        logits, value, _ = model(obs, model.initial_state(obs.shape[0]))
    finally:
        for h in handles:
            h.remove()
    return captured, logits, value, captured.pop("lstm_input", None)


def _layer_stats(name: str, out: torch.Tensor) -> LayerStats:
    """Statistics of one layer's outputs (B, ...) over B states; a conv's units are
    (channel, position) pairs."""
    x = out.reshape(out.shape[0], -1).double()
    return LayerStats(
        name=name,
        mean=float(x.mean()),
        saturated=float((x < ELU_SATURATED_BELOW).double().mean()),
        spread=float(x.std(dim=0).mean()),
    )


def _band_label(lo: float, hi: float) -> str:
    return f">{lo:g} m" if math.isinf(hi) else f"{lo:g}-{hi:g} m"


def front_clearance(ranges: np.ndarray, fraction: float) -> np.ndarray:
    """Min range (m) over the middle ``fraction`` of the beams (the ones ahead), per robot."""
    n = ranges.shape[-1]
    width = max(1, int(round(n * fraction)))
    lo = (n - width) // 2
    return ranges[..., lo : lo + width].min(axis=-1)


def _rollout_bands(
    model: ActorCritic, sim: NavSim, obs: np.ndarray, cfg: DiagnoseConfig
) -> list[ClearanceBand]:
    """p(forward) by front-clearance band over a stochastic rollout of all robots (actions
    drawn from the policy with a seeded numpy generator; the LSTM state is zeroed where
    an episode starts, as in training)."""
    edges = list(cfg.clearance_bands) + [math.inf]
    sums = np.zeros(len(edges) - 1)
    counts = np.zeros(len(edges) - 1, dtype=np.int64)
    rng = np.random.default_rng(cfg.seed)
    state = model.initial_state(sim.num_robots)
    obs_t = torch.from_numpy(obs)
    for _ in range(cfg.rollout_steps):
        logits, _, state = model(obs_t, state)
        probs = F.softmax(logits.double(), dim=1).numpy()
        band = np.searchsorted(edges, front_clearance(sim.ranges, cfg.front_beam_fraction), side="right") - 1
        band = np.clip(band, 0, len(sums) - 1)
        np.add.at(sums, band, probs[:, FORWARD])
        np.add.at(counts, band, 1)
        cumulative = probs.cumsum(axis=1)
        actions = (rng.random((len(probs), 1)) > cumulative).sum(axis=1).clip(0, probs.shape[1] - 1)
        r = sim.step(actions)
        done = r.terminated | r.truncated
        obs_t = torch.from_numpy(sim.reset_done() if done.any() else r.obs)
        if state is not None and done.any():
            keep = torch.from_numpy(~done).float().unsqueeze(1)
            state = (state[0] * keep, state[1] * keep)
    return [
        ClearanceBand(
            label=_band_label(edges[i], edges[i + 1]),
            lo=edges[i],
            hi=edges[i + 1],
            steps=int(counts[i]),
            p_forward=float(sums[i] / counts[i]) if counts[i] else math.nan,
        )
        for i in range(len(sums))
    ]


def diagnose(
    model: ActorCritic,
    map_: str | Path | OccupancyMap,
    sim_config: SimConfig | None = None,
    config: DiagnoseConfig | None = None,
) -> Diagnosis:
    """Activation statistics of ``model`` on ``config.states`` start states of ``map_``
    (drawn with the task's episode sampler; ``sim_config`` = the checkpoint's simulator
    config), and the verdict whether its LSTM is saturated."""
    cfg = config or DiagnoseConfig()
    cfg.check()
    sim = NavSim(map_, num_robots=cfg.states, config=sim_config, max_steps=cfg.max_steps)
    if sim.obs_size != observation_size(model.spec.num_beams, model.spec.visit_features):
        raise ValueError(
            f"diagnose: the network reads {model.spec.num_beams} beams and {model.spec.visit_features} "
            f"visit values, the simulator config has {sim.config.laser.num_beams} and "
            f"{sim.config.observation.visit_sectors}"
        )
    obs = sim.reset(seed=cfg.seed)
    was_training = model.training
    model.eval()
    try:
        with step_inference():
            captured, logits, value, lstm_input = _hooked_forward(model, torch.from_numpy(obs))
            layers = [_layer_stats(name, captured[name]) for name in TRUNK_LAYERS if name in captured]
            if layers and layers[-1].name == "feature_norm":
                layers[-1].name = "fc2+norm"
            p_forward = F.softmax(logits.double(), dim=1)[:, FORWARD]
            h_std: float | None = None
            gate_sat: dict[str, float] = {}
            if lstm_input is not None:
                # From the zero state h = c = 0: the gates are W_ih x + b_ih + b_hh.
                gates = F.linear(lstm_input, model.lstm.weight_ih, model.lstm.bias_ih + model.lstm.bias_hh)
                for name, chunk in zip(LSTM_GATES, gates.chunk(4, dim=1), strict=True):
                    gate_sat[name] = float((chunk.abs() > GATE_SATURATED_ABOVE).double().mean())
                h, _ = model.lstm(lstm_input, model.initial_state(obs.shape[0]))
                h_std = float(h.double().std(dim=0).mean())
            bands = _rollout_bands(model, sim, obs, cfg) if cfg.rollout_steps > 0 else []
    finally:
        model.train(was_training)
    saturated = h_std is not None and h_std < H_STD_SATURATED_BELOW
    if saturated:
        verdict = (
            f"LSTM saturated: its output does not depend on the input (h std {h_std:.3g} < "
            f"{H_STD_SATURATED_BELOW:g})"
        )
    else:
        verdict = "healthy"
    name = map_.name if isinstance(map_, OccupancyMap) else str(map_)
    return Diagnosis(
        map=name,
        states=cfg.states,
        layers=layers,
        lstm_h_std=h_std,
        gate_saturation=gate_sat,
        value_std=float(value.double().std()),
        p_forward_mean=float(p_forward.mean()),
        p_forward_std=float(p_forward.std()),
        bands=bands,
        saturated=saturated,
        verdict=verdict,
    )
