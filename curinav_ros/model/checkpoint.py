"""Checkpoints: written atomically, loaded as untrusted input.

A checkpoint is a plain dict of tensors and primitives (so
``torch.load(weights_only=True)`` can read it) holding the weights, the
optimizer statistics, the configs, the map and the counters, under a format
name and version. Loading validates all of it and raises ``CheckpointError``
with a one-line reason: missing, truncated, not a curinav checkpoint, another
format version, or another architecture / observation size.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

import torch

from curinav_ros.core.config import ConfigError, SimConfig
from curinav_ros.core.files import atomic_write_bytes
from curinav_ros.core.observation import observation_size
from curinav_ros.model.config import TrainConfig
from curinav_ros.model.networks import ICM, ActorCritic
from curinav_ros.model.specs import IcmSpec, NetworkSpec, model_specs, spec_from_dict
from curinav_ros.resources import bundled_model_path

FORMAT = "curinav-checkpoint"
VERSION = 1
# The files of a run directory that hold a checkpoint: the latest and the best validated.
CHECKPOINT = "checkpoint.pt"
BEST = "best.pt"


class CheckpointError(ValueError):
    """A checkpoint cannot be used; the message says which file and why."""


def save_checkpoint(
    path: str | Path,
    *,
    actor_critic: ActorCritic,
    icm: ICM | None,
    config: TrainConfig,
    counters: dict[str, float],
    optim_ac: dict | None = None,
    optim_icm: dict | None = None,
    actor_critic_weights: dict[str, torch.Tensor] | None = None,
) -> None:
    """Write a run's checkpoint atomically. ``actor_critic_weights``, a state dict of
    ``actor_critic``'s network, is saved in place of its own weights (best.pt: the
    weights that were evaluated)."""
    if actor_critic_weights is None:
        actor_critic_weights = actor_critic.state_dict()
    data = {
        "format": FORMAT,
        "version": VERSION,
        "network": actor_critic.spec.to_dict(),
        "icm_network": icm.spec.to_dict() if icm is not None else None,
        "obs_size": observation_size(actor_critic.spec.num_beams, actor_critic.spec.visit_features),
        "actor_critic": actor_critic_weights,
        "icm": icm.state_dict() if icm is not None else None,
        "optim_actor_critic": optim_ac,
        "optim_icm": optim_icm,
        "train_config": config.to_dict(),
        "map": config.run.map,
        "counters": dict(counters),
    }
    atomic_write_bytes(Path(path), lambda f: torch.save(data, f))


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Read and validate a checkpoint; returns its dict (see ``save_checkpoint``)."""
    path = Path(path)
    if path.is_dir():
        inside = [path / name for name in (BEST, CHECKPOINT) if (path / name).is_file()]
        hint = f"; the run's checkpoints: {', '.join(map(str, inside))}" if inside else ""
        raise CheckpointError(f"{path}: a directory, not a checkpoint file{hint}")
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unpickler failure means an unusable file
        # Not torch's message: it may advise weights_only=False, never right for an untrusted file.
        raise CheckpointError(
            f"{path}: not a readable checkpoint (truncated or corrupt: {type(exc).__name__})"
        ) from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a curinav checkpoint (no '{FORMAT}' format marker)")
    if data.get("version") != VERSION:
        raise CheckpointError(
            f"{path}: checkpoint format version {data.get('version')!r}, this curinav reads {VERSION}"
        )
    for key in ("network", "actor_critic", "train_config", "counters", "obs_size"):
        if key not in data:
            raise CheckpointError(f"{path}: checkpoint lacks '{key}'")
    try:
        data["train_config_obj"] = TrainConfig.from_dict(data["train_config"], f"{path}: train_config")
        # with the input normalization's statistics (z-scores) checked: shapes, finite, std > 0
        spec = spec_from_dict(NetworkSpec, data["network"], f"{path}: network")
        icm_spec = (
            spec_from_dict(IcmSpec, data["icm_network"], f"{path}: icm_network")
            if data.get("icm_network") is not None
            else None
        )
    except ConfigError as exc:
        raise CheckpointError(str(exc)) from None
    sim: SimConfig = data["train_config_obj"].sim
    obs_size = observation_size(spec.num_beams, spec.visit_features)
    if data["obs_size"] != obs_size or spec.num_beams != sim.laser.num_beams:
        raise CheckpointError(
            f"{path}: observation size mismatch: network reads {spec.num_beams} beams "
            f"(obs {data['obs_size']}), its simulator config has {sim.laser.num_beams}"
        )
    if spec.visit_features != sim.observation.visit_sectors:
        raise CheckpointError(
            f"{path}: observation size mismatch: network reads {spec.visit_features} visit values, "
            f"its simulator config has observation.visit_sectors {sim.observation.visit_sectors}"
        )
    data["network_spec"] = spec
    data["icm_spec"] = icm_spec
    _check_state(path, "actor_critic", ActorCritic(spec), data["actor_critic"])
    if icm_spec is not None:
        _check_state(path, "icm", ICM(icm_spec), data.get("icm"))
    return data


def _check_state(path: Path, name: str, model: torch.nn.Module, state: Any) -> None:
    expected = model.state_dict()
    if not isinstance(state, dict):
        raise CheckpointError(f"{path}: '{name}' weights are missing")
    missing = sorted(set(expected) - set(state))
    extra = sorted(set(state) - set(expected))
    if missing or extra:
        raise CheckpointError(
            f"{path}: architecture mismatch in '{name}': missing {missing[:3]}, unexpected {extra[:3]}"
        )
    for key, tensor in expected.items():
        got = state[key]
        if not isinstance(got, torch.Tensor) or got.shape != tensor.shape:
            shape = tuple(got.shape) if isinstance(got, torch.Tensor) else type(got).__name__
            raise CheckpointError(
                f"{path}: architecture mismatch in '{name}.{key}': "
                f"expected {tuple(tensor.shape)}, got {shape}"
            )
        if not torch.isfinite(got).all():
            raise CheckpointError(f"{path}: '{name}.{key}' holds NaN or infinite weights")


def network_differences(spec: NetworkSpec, data: dict[str, Any]) -> list[str]:
    """The fields of a loaded checkpoint's network spec that differ from ``spec``, the
    network a config builds (empty: the checkpoint's weights fit it)."""
    built, theirs = spec.to_dict(), data["network_spec"].to_dict()
    return [k for k in sorted(set(built) | set(theirs)) if built.get(k) != theirs.get(k)]


def build_models(data: dict[str, Any]) -> tuple[ActorCritic, ICM | None]:
    """Models with the weights of a validated checkpoint dict."""
    actor_critic = ActorCritic(data["network_spec"])
    actor_critic.load_state_dict(data["actor_critic"])
    icm = None
    if data["icm_spec"] is not None:
        icm = ICM(data["icm_spec"])
        icm.load_state_dict(data["icm"])
    return actor_critic, icm


def init_source(name: str) -> Path:
    """``run.init_from``: a checkpoint path, or the name of a bundled model."""
    path = Path(name).expanduser()
    if path.is_file() or path.suffix or "/" in name:
        return path
    return bundled_model_path(name if name.endswith(".pt") else f"{name}.pt")


def initial_weights(config: TrainConfig, actor_critic: ActorCritic, icm: ICM | None) -> str:
    """The weights of ``config.run.init_from`` into the models a new run built from
    ``config``; returns what was taken (a line for run.log). The checkpoint must hold the
    network and the observation ``config`` builds; a CheckpointError names what differs."""
    path = init_source(config.run.init_from)
    where = f"run.init_from {config.run.init_from!r}"
    if not path.is_file():
        raise CheckpointError(f"{where}: no checkpoint file at {path}")
    data = load_checkpoint(path)
    differing = network_differences(actor_critic.spec, data)
    sim, their_sim = config.sim, data["train_config_obj"].sim
    for section in ("laser", "observation"):
        ours, other = asdict(getattr(sim, section)), asdict(getattr(their_sim, section))
        differing += [f"sim.{section}.{k}" for k in sorted(ours) if ours[k] != other.get(k)]
    if differing:
        raise CheckpointError(
            f"{where}: {path} holds another network or observation than this config builds; "
            f"differing: {', '.join(differing)}"
        )
    theirs, their_icm = build_models(data)
    actor_critic.load_state_dict(theirs.state_dict())
    taken = "actor-critic"
    if icm is not None and their_icm is not None and their_icm.spec == icm.spec:
        icm.load_state_dict(their_icm.state_dict())
        taken += " and ICM"
    elif icm is not None:
        why = "holds none" if their_icm is None else "holds another"
        taken += f" (ICM from network.init: the checkpoint {why})"
    steps = int(data["counters"].get("env_steps", 0))
    return f"initial weights from {path}: {taken}, trained {steps:,} env steps"


def save_policy_weights(source: str | Path, target: str | Path) -> dict[str, Any]:
    """The part of checkpoint ``source`` a policy runs from, written to ``target``: the
    actor-critic's weights, the config and the counters, without the ICM and the optimizer
    statistics (what the bundled and published models hold). Returns ``source``'s dict."""
    data = load_checkpoint(source)
    actor_critic, _ = build_models(data)
    save_checkpoint(target, actor_critic=actor_critic, icm=None, config=data["train_config_obj"],
                    counters=data["counters"])  # fmt: skip
    return data


def save_random_policy(
    path: str | Path, sim_config: SimConfig | None = None, seed: int = 0, use_lstm: bool = True
) -> None:
    """An untrained but valid checkpoint (for tests and smoke runs)."""
    sim = sim_config or SimConfig()
    base = TrainConfig()
    config = TrainConfig.from_dict(
        {**base.to_dict(), "sim": sim.to_dict(), "network": {"use_lstm": use_lstm}}
    )
    spec, _ = model_specs(config)
    torch.manual_seed(seed)
    model = ActorCritic(spec)
    save_checkpoint(
        path, actor_critic=model, icm=None, config=config, counters={"env_steps": 0, "updates": 0}
    )
