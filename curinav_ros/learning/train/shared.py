"""What every A3C worker of one machine shares, and how it is built: the models
in shared memory, Adam whose statistics live there too (SPEC.md: A3C; as in the
compact PyTorch A3C implementations), the per-worker counters and the stop flag.

``SharedTraining`` is the one-machine ``ParameterStore``: the protocol a Worker
trains against (pull the weights, push gradients, add to its counter row);
``distributed.RemoteStore`` is the other one, a parameter server over RPC.
Nothing here holds a lock, so a child killed at any moment blocks nobody.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

import torch

from curinav_ros.model.config import TrainConfig
from curinav_ros.model.networks import ICM, ActorCritic, initialize
from curinav_ros.model.specs import model_specs
from curinav_ros.processes import parent_alive

# Per-worker running totals, one row per worker (one writer each, so no lock:
# see processes.py) plus a last row for the totals of earlier starts of a
# resumed run. The coordinator sums the rows.
COUNTS = (
    "env_steps",  # robot-steps, K x B per update
    "updates",
    "episodes",  # training episodes ended (stochastic policy)
    "episodes_reached",
    "episodes_collided",
    "entropy_sum",
    "entropy_steps",
    "intrinsic_sum",
    "intrinsic_steps",
    "intrinsic_clipped",  # transitions whose R_i hit icm.intrinsic_clip
    "episode_steps",  # summed length of the ended training episodes
    "turns",  # turn actions taken (a turn in place costs r_position)
    "curriculum_widenings",  # times a worker widened its goal range (curriculum.step each)
    # per-update losses, summed (divide by "updates"): for --tensorboard
    "policy_loss_sum",
    "value_loss_sum",
    "icm_inverse_loss_sum",
    "icm_forward_loss_sum",
    "map_switches",  # moves to the next map of run.maps
    "map_switch_s",  # seconds the training thread spent in them (swap, new episodes, any wait)
    "map_wait_s",  # of which waiting for a map the background thread had not finished
)
_C = {name: i for i, name in enumerate(COUNTS)}


class CountRow:
    """One worker's row of the shared counters (COUNTS); only that worker adds to it."""

    def __init__(self, row: torch.Tensor) -> None:
        self.row = row

    def add(self, **amounts: float) -> None:
        for name, amount in amounts.items():
            self.row[_C[name]] += amount


class SharedAdam(torch.optim.Adam):
    def __init__(
        self,
        params: Iterable[torch.nn.Parameter],
        lr: float,
        betas: tuple[float, float],
        eps: float,
    ) -> None:
        super().__init__(params, lr=lr, betas=betas, eps=eps)
        # Create the state eagerly (torch creates it lazily on the first step,
        # which would be per process) and move it to shared memory.
        for group in self.param_groups:
            for p in group["params"]:
                state = self.state[p]
                state["step"] = torch.zeros(())
                state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                state["step"].share_memory_()
                state["exp_avg"].share_memory_()
                state["exp_avg_sq"].share_memory_()

    def load_shared_state(self, state_dict: dict) -> None:
        """Load saved statistics in place, keeping them in shared memory."""
        saved = state_dict["state"]
        params = [p for g in self.param_groups for p in g["params"]]
        for index, p in enumerate(params):
            if index not in saved:
                continue
            for key in ("step", "exp_avg", "exp_avg_sq"):
                self.state[p][key].copy_(saved[index][key])


@dataclass
class SharedTraining:
    """What every worker shares: the models, their optimizers, counters, stop flag.
    Nothing here holds a lock, so a child killed at any moment blocks nobody."""

    actor_critic: ActorCritic
    icm: ICM | None
    optim_ac: torch.optim.Optimizer
    optim_icm: torch.optim.Optimizer | None
    counts: torch.Tensor  # (workers + 1, len(COUNTS)) float64, shared memory
    stop_flag: torch.Tensor  # (1,) uint8, shared memory; set by the coordinator only
    lr_scale: torch.Tensor  # (1,) float64, shared memory; set by the coordinator only

    @staticmethod
    def make_lr_scale() -> torch.Tensor:
        return torch.ones(1, dtype=torch.float64).share_memory_()

    @staticmethod
    def make_counts(workers: int) -> torch.Tensor:
        return torch.zeros(workers + 1, len(COUNTS), dtype=torch.float64).share_memory_()

    @staticmethod
    def make_stop_flag() -> torch.Tensor:
        return torch.zeros(1, dtype=torch.uint8).share_memory_()

    def totals(self) -> dict[str, float]:
        return dict(zip(COUNTS, self.counts.sum(0).tolist(), strict=True))

    def total(self, name: str) -> int:
        return int(self.counts[:, _C[name]].sum())

    def set_carried(self, **values: float) -> None:
        """The totals of a resumed run's earlier starts (the last row)."""
        for name, value in values.items():
            self.counts[-1, _C[name]] = float(value)

    def request_stop(self) -> None:
        self.stop_flag[0] = 1

    def stop_requested(self) -> bool:
        return bool(self.stop_flag[0])

    def should_stop(self) -> bool:
        """For a child: the coordinator asked to stop, or it is gone (SIGKILL)."""
        return self.stop_requested() or not parent_alive()

    # Where a worker's gradients go and where its weights come from (ParameterStore):
    # here the shared-memory models; learning/train/distributed.py has the RPC one.
    def set_learning_rates(self, config: TrainConfig) -> None:
        """The rates of this process's optimizer copies (their statistics are
        shared): from the schedule over the global env steps and the drop."""
        a3c = config.a3c
        factor = float(self.lr_scale[0])
        if a3c.lr_anneal_env_steps > 0:
            factor *= a3c.lr_factor(self.total("env_steps"))
        if factor != 1.0:
            _set_lr(self.optim_ac, a3c.lr * factor)
            if self.optim_icm is not None:
                _set_lr(self.optim_icm, config.icm.lr * factor)

    def apply_gradients(self, part: str, grads: list[torch.Tensor | None]) -> None:
        """One optimizer step of the shared ``part`` ("actor_critic" or "icm")
        with ``grads``, one per parameter."""
        if part == "actor_critic":
            model, optimizer = self.actor_critic, self.optim_ac
        else:
            model, optimizer = self.icm, self.optim_icm
        for param, grad in zip(model.parameters(), grads, strict=True):
            param.grad = grad
        optimizer.step()

    def pull(self, actor_critic: ActorCritic, icm: ICM | None) -> None:
        """Copy the shared weights into a worker's local models."""
        actor_critic.load_state_dict(self.actor_critic.state_dict())
        if icm is not None:
            icm.load_state_dict(self.icm.state_dict())


class ParameterStore(Protocol):
    """What a Worker trains against: ``SharedTraining`` (one machine, shared
    memory) or ``distributed.RemoteStore`` (a parameter server over RPC)."""

    actor_critic: ActorCritic  # its weights are the ones a worker pulls
    icm: ICM | None
    counts: torch.Tensor  # (rows, len(COUNTS)): a worker adds to its own row

    def should_stop(self) -> bool: ...
    def set_learning_rates(self, config: TrainConfig) -> None: ...
    def apply_gradients(self, part: str, grads: list[torch.Tensor | None]) -> None: ...
    def pull(self, actor_critic: ActorCritic, icm: ICM | None) -> None: ...


def _set_lr(optimizer: torch.optim.Optimizer, lr: float) -> None:
    for group in optimizer.param_groups:
        group["lr"] = lr


def build_shared(config: TrainConfig) -> SharedTraining:
    """A new run's shared state: the models of ``model_specs(config)`` with the
    initial weights of run.seed, their shared Adam optimizers, zero counters."""
    torch.manual_seed(config.run.seed)  # reproducible initial weights
    ac_spec, icm_spec = model_specs(config)
    actor_critic = ActorCritic(ac_spec)
    initialize(actor_critic, config.network.init)
    actor_critic.share_memory()
    a3c = config.a3c
    optim_ac = SharedAdam(actor_critic.parameters(), lr=a3c.lr, betas=a3c.betas, eps=a3c.eps)
    icm = optim_icm = None
    if icm_spec is not None:
        icm = ICM(icm_spec)
        icm.share_memory()
        optim_icm = SharedAdam(icm.parameters(), lr=config.icm.lr, betas=a3c.betas, eps=a3c.eps)
    return SharedTraining(
        actor_critic=actor_critic,
        icm=icm,
        optim_ac=optim_ac,
        optim_icm=optim_icm,
        counts=SharedTraining.make_counts(config.run.workers),
        stop_flag=SharedTraining.make_stop_flag(),
        lr_scale=SharedTraining.make_lr_scale(),
    )
