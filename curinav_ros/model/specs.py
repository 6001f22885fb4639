"""What the networks are, without torch: the architecture specs every
checkpoint stores, the weight-initialization schemes, and the one factory that
builds both specs of a training config (``model_specs``, which reads the
config's z-score statistics once).

The trainer and the random-policy checkpoint build their specs with
``model_specs``; the checkpoint loader rebuilds them from a checkpoint's stored
dicts with ``spec_from_dict``; ``networks.py`` builds the torch modules of a
spec. ``model/config.py`` validates ``network.init`` against
``INIT_SCHEMES`` from here, without importing torch.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Protocol, TypeVar

from curinav_ros.core.config import ConfigError, SimConfig, build_dataclass
from curinav_ros.core.observation import observation_size
from curinav_ros.core.world import NUM_ACTIONS
from curinav_ros.model.normalization import (
    NormalizationError,
    check_normalization,
    icm_normalization,
    network_normalization,
    parse_float_tuple,
    zscore_stats_for,
)

# Weight initializations of the actor-critic (NetworkConfig.init):
#   "torch": PyTorch's layer defaults;
#   "a3c": the compact PyTorch A3C's scheme (ikostrikov/pytorch-a3c, which the
#     authors' code forks): Xavier-uniform weights and zero biases, the policy
#     head's weight columns rescaled to norm 0.01 (the first policy is uniform
#     whatever the seed) and the value head's to norm 1, zero LSTM biases.
INIT_SCHEMES = ("torch", "a3c")


@dataclass(frozen=True)
class NetworkSpec:
    """Architecture of the actor-critic (stored in checkpoints, checked on load)."""

    num_beams: int = 72
    use_lstm: bool = True
    # Fixed factor on the laser input (observation: range / max range). With
    # Adam's per-parameter step of ~lr, inputs of a few hundredths (walls near
    # the robot) take many updates to matter; 1.0 = the observation as is.
    laser_gain: float = 1.0
    conv_channels: int = 8
    conv1_kernel: int = 5
    conv2_kernel: int = 3
    conv_stride: int = 2
    fc1: int = 64
    fc2: int = 16
    lstm_cells: int = 16
    num_actions: int = NUM_ACTIONS
    # Inputs of the visit memory between the laser and the goal (sim.observation.visit_sectors;
    # 0: none, the paper's observation). They enter the recurrent core beside the goal.
    visit_features: int = 0
    # LayerNorm on the trunk's features (after fc2) before the LSTM and heads; off =
    # the paper's network. Unbounded ELU features let the LSTM's gates saturate,
    # after which its output no longer depends on the input and gets no gradient.
    feature_norm: bool = False
    # "scale": the observation as is (SPEC.md's map-independent scaling); "zscore":
    # (obs - input_mean) / input_std per input (num_beams + visit_features + 3 values each), the
    # authors' normalization with statistics of the training map (normalization.py).
    input_normalization: str = "scale"
    input_mean: tuple[float, ...] = field(default=(), metadata={"parse": parse_float_tuple})
    input_std: tuple[float, ...] = field(default=(), metadata={"parse": parse_float_tuple})

    def __post_init__(self) -> None:
        """A spec that exists is usable: its input normalization fits the network's input
        (NormalizationError otherwise), so the networks built from it need not check."""
        size = observation_size(self.num_beams, self.visit_features)
        check_normalization(self.input_normalization, self.input_mean, self.input_std, size, "network")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class IcmSpec:
    num_beams: int = 72
    laser_gain: float = 1.0  # as NetworkSpec.laser_gain
    encoder: tuple[int, int, int] = (128, 64, 16)
    inverse_hidden: int = 32
    forward_hidden: tuple[int, int] = (64, 32)
    num_actions: int = NUM_ACTIONS
    # As NetworkSpec's, over the laser beams only (the ICM reads no goal).
    input_normalization: str = "scale"
    laser_mean: tuple[float, ...] = field(default=(), metadata={"parse": parse_float_tuple})
    laser_std: tuple[float, ...] = field(default=(), metadata={"parse": parse_float_tuple})

    def __post_init__(self) -> None:
        """As NetworkSpec's: the normalization fits the laser input."""
        mode, mean, std = self.input_normalization, self.laser_mean, self.laser_std
        check_normalization(mode, mean, std, self.num_beams, "icm_network")

    def to_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


Spec = TypeVar("Spec", NetworkSpec, IcmSpec)


class ModelConfig(Protocol):
    """What ``model_specs`` reads of a training config (``model/config.py``'s
    TrainConfig, which imports this file: so named here by its shape)."""

    network: Any  # NetworkConfig: use_lstm, laser_gain, feature_norm, input_normalization, zscore_stats
    icm: Any  # IcmConfig: enabled
    sim: SimConfig


def model_specs(config: ModelConfig) -> tuple[NetworkSpec, IcmSpec | None]:
    """The actor-critic's and (with icm.enabled) the ICM's spec of a training
    config. The z-score statistics (network.input_normalization: zscore) are read
    once and go into both specs, so every model built from them, and every
    checkpoint, carries them."""
    beams = config.sim.laser.num_beams
    net = config.network
    stats = zscore_stats_for(net, config.sim)
    actor_critic = NetworkSpec(
        num_beams=beams,
        use_lstm=net.use_lstm,
        laser_gain=net.laser_gain,
        feature_norm=net.feature_norm,
        lstm_cells=net.lstm_cells,
        visit_features=config.sim.observation.visit_sectors,
        **network_normalization(stats),
    )
    icm = None
    if config.icm.enabled:
        icm = IcmSpec(num_beams=beams, laser_gain=net.laser_gain, **icm_normalization(stats))
    return actor_critic, icm


def spec_from_dict(cls: type[Spec], data: Any, where: str) -> Spec:
    """A spec from its stored dict (a checkpoint's), checked: ConfigError naming
    ``where`` and the field otherwise."""
    try:
        return build_dataclass(cls, data, where)
    except NormalizationError as exc:  # the spec's own check, which knows no file
        raise ConfigError(f"{where}: {exc.reason}") from None
