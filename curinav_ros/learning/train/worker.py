"""One A3C worker: owns a simulator of B robots, collects rollouts of K steps
with a local copy of the shared networks, and pushes gradients to them.

The rollout runs without autograd; the update then re-runs the networks over
the whole rollout at once (the feed-forward layers batched over all T x B
steps), which gives the same gradients as keeping the graph step by step.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from curinav_ros.core.config import TaskConfig
from curinav_ros.core.mapstream import MapPrefetcher, MapRotation, MapStream
from curinav_ros.core.sim import NavSim
from curinav_ros.core.world import FORWARD
from curinav_ros.learning.train.losses import a3c_loss, icm_loss, intrinsic_reward, n_step_returns
from curinav_ros.learning.train.shared import CountRow, ParameterStore, SharedTraining
from curinav_ros.model.config import CurriculumConfig, TrainConfig
from curinav_ros.model.networks import ICM, ActorCritic, LstmState, step_inference
from curinav_ros.processes import ignore_stop_signals

# Where a worker's time goes, as `curinav bench train --breakdown` reports it.
PHASES = ("simulator", "forward", "icm", "backward", "optimizer", "sync")


@dataclass
class Rollout:
    obs: torch.Tensor  # (T, B, obs)
    next_laser: torch.Tensor  # (T, B, beams): laser after each step (before any reset)
    actions: torch.Tensor  # (T, B) long
    rewards: torch.Tensor  # (T, B) extrinsic
    terminated: torch.Tensor  # (T, B) float
    truncated: torch.Tensor  # (T, B) float
    truncated_values: torch.Tensor  # (T, B): V(final obs) where truncated, else 0
    starts: torch.Tensor  # (T, B): 1.0 where an episode starts at this step
    state: LstmState | None  # LSTM state entering the rollout (detached)
    bootstrap: torch.Tensor  # (B,) V(s_T)


def _masked(state: LstmState | None, starts: torch.Tensor) -> LstmState | None:
    """Zero the LSTM state of robots whose episode starts now."""
    if state is None:
        return None
    keep = (1.0 - starts).unsqueeze(1)
    return state[0] * keep, state[1] * keep


class GoalCurriculum:
    """The goal-distance curriculum of one worker: the sampler draws goals in
    [sim.task.goal_distance_min, upper]; ``upper`` starts at curriculum.start_max
    and widens by curriculum.step once a window of this worker's episodes reaches
    curriculum.success, up to goal_distance_max. Disabled, ``upper`` is 0."""

    def __init__(self, config: CurriculumConfig, task: TaskConfig, sim: NavSim) -> None:
        self.config, self.task, self.sim = config, task, sim
        self.upper = 0.0
        self.window = [0, 0]  # episodes ended, reached in the current window
        if config.enabled:
            self.upper = min(config.start_max, task.goal_distance_max)
            sim.sampler.set_goal_distance_range(task.goal_distance_min, self.upper)

    @property
    def active(self) -> bool:
        return self.upper > 0.0

    def record(self, ended: int, reached: int) -> bool:
        """Count ended episodes (``reached`` of them at their goal); True when the
        range widened."""
        self.window[0] += ended
        self.window[1] += reached
        if self.window[0] < self.config.window_episodes:
            return False
        reached_enough = self.window[1] >= self.config.success * self.window[0]
        widen = reached_enough and self.upper < self.task.goal_distance_max
        if widen:
            self.upper = min(self.upper + self.config.step, self.task.goal_distance_max)
            self.sim.sampler.set_goal_distance_range(self.task.goal_distance_min, self.upper)
        self.window = [0, 0]
        return widen


class Worker:
    """Collects rollouts of the shared policy and pushes A3C + ICM updates.
    Its map (``MapRotation``), goal curriculum (``GoalCurriculum``) and
    counters (``CountRow``) are kept by small classes of their own."""

    def __init__(self, rank: int, config: TrainConfig, shared: ParameterStore, seed: int) -> None:
        self.rank = rank
        self.config = config
        self.shared = shared
        self.counts = CountRow(shared.counts[rank])  # this worker's own row
        run = config.run
        self.rotation = MapRotation(
            run.maps, seed, config.sim, run.map, run.map_switch_episodes, run.map_prefetch
        )
        self.sim = NavSim(self.rotation.first, run.robots_per_worker, config.sim)
        self.curriculum = GoalCurriculum(config.curriculum, config.sim.task, self.sim)
        self.beams = config.sim.laser.num_beams
        self.actor_critic = ActorCritic(shared.actor_critic.spec)
        self.icm = ICM(shared.icm.spec) if shared.icm is not None else None
        self.obs = torch.from_numpy(self.sim.reset(seed=seed))
        b = self.sim.num_robots
        self.state = self.actor_critic.initial_state(b)
        self.starts = torch.ones(b)
        # Seconds per phase (PHASES) when profiling (`curinav bench train --breakdown`).
        self.timings: dict[str, float] | None = None

    # Where the parts keep their state (read by tests and benchmarks).
    @property
    def maps(self) -> MapStream | None:
        return self.rotation.stream

    @property
    def prefetch(self) -> MapPrefetcher | None:
        return self.rotation.prefetch

    @property
    def map_label(self) -> str:
        return self.rotation.label

    @property
    def map_index(self) -> int:
        return self.rotation.index

    @property
    def episodes_on_map(self) -> int:
        return self.rotation.episodes

    @property
    def curriculum_max(self) -> float:
        return self.curriculum.upper

    def _curriculum(self, ended: int, reached: int) -> None:
        if self.curriculum.record(ended, reached):
            self.counts.add(curriculum_widenings=1)

    @contextmanager
    def _phase(self, name: str) -> Iterator[None]:
        if self.timings is None:
            yield
            return
        t0 = time.perf_counter()
        yield
        self.timings[name] += time.perf_counter() - t0

    def collect(self) -> Rollout:
        with step_inference():
            return self._collect()

    def _collect(self) -> Rollout:
        k = self.config.a3c.rollout_steps
        b = self.sim.num_robots
        model = self.actor_critic
        entering = self.state
        obs, next_laser, actions, rewards = [], [], [], []
        terminated, truncated, trunc_values, starts = [], [], [], []
        for _ in range(k):
            with self._phase("forward"):
                state = _masked(self.state, self.starts)
                logits, _, self.state = model(self.obs, state)
                action = torch.multinomial(F.softmax(logits, dim=1), 1).squeeze(1)
            with self._phase("simulator"):
                r = self.sim.step(action.numpy())
            step_obs = torch.from_numpy(r.obs)
            tv = torch.zeros(b)
            if r.truncated.any():  # the step cap is not terminal: bootstrap from V(final obs)
                tv = torch.where(torch.from_numpy(r.truncated), model(step_obs, self.state)[1], tv)
            obs.append(self.obs)
            next_laser.append(step_obs[:, : self.beams])
            actions.append(action)
            rewards.append(torch.from_numpy(r.reward).float())
            terminated.append(torch.from_numpy(r.terminated).float())
            truncated.append(torch.from_numpy(r.truncated).float())
            trunc_values.append(tv)
            starts.append(self.starts)
            done = r.terminated | r.truncated
            if done.any():
                with self._phase("simulator"):
                    self.obs = torch.from_numpy(self.sim.reset_done())
                ended, reached = int(done.sum()), int(r.info["reached"].sum())
                self.rotation.episodes_ended(ended)
                if self.curriculum.active:
                    self._curriculum(ended, reached)
                self.counts.add(
                    episodes=ended,
                    episodes_reached=reached,
                    episodes_collided=int(r.info["collided"].sum()),
                    episode_steps=int(r.info["steps"][done].sum()),
                )
            else:
                self.obs = step_obs
            self.starts = torch.from_numpy(done).float()
            if b == 1 and done[0]:
                break  # the paper's rollout: shorter at episode end
        with self._phase("forward"):
            bootstrap = model(self.obs, _masked(self.state, self.starts))[1]
        return Rollout(
            obs=torch.stack(obs),
            next_laser=torch.stack(next_laser),
            actions=torch.stack(actions),
            rewards=torch.stack(rewards),
            terminated=torch.stack(terminated),
            truncated=torch.stack(truncated),
            truncated_values=torch.stack(trunc_values),
            starts=torch.stack(starts),
            state=None if entering is None else (entering[0].detach(), entering[1].detach()),
            bootstrap=bootstrap,
        )

    def switch_map_if_due(self) -> bool:
        """Between rollouts: after run.map_switch_episodes episodes on this map, move
        every robot to the stream's next map. The running episodes end there as a
        truncation (the last rollout bootstrapped from V(s_T)), new ones start, and
        the LSTM state is zeroed."""
        if not self.rotation.due():
            return False
        t0 = time.perf_counter()
        prepared, waited = self.rotation.advance()
        with self._phase("simulator"):
            self.obs = torch.from_numpy(self.sim.set_map(prepared))
        self.starts = torch.ones(self.sim.num_robots)
        self.counts.add(map_switches=1, map_switch_s=time.perf_counter() - t0)
        if waited is not None:
            self.counts.add(map_wait_s=waited)
        return True

    def update(self, ro: Rollout) -> None:
        a3c, icm_cfg = self.config.a3c, self.config.icm
        t, b = ro.actions.shape
        self.shared.set_learning_rates(self.config)
        rewards = ro.rewards
        if self.icm is not None:
            with self._phase("icm"):
                inv_logits, fwd_err = self.icm(
                    ro.obs[..., : self.beams].reshape(t * b, -1),
                    ro.next_laser.reshape(t * b, -1),
                    ro.actions.reshape(-1),
                )
                r_i = intrinsic_reward(fwd_err, icm_cfg.intrinsic_clip, icm_cfg.lambda_i).reshape(t, b)
                rewards = rewards + r_i
                loss_icm = icm_loss(inv_logits, fwd_err, ro.actions.reshape(-1), icm_cfg.lambda_f)
                self._apply(loss_icm.total, self.icm, "icm", clip=None)
        with self._phase("backward"):
            logits, values, _ = self.actor_critic.unroll(ro.obs, ro.state, ro.starts)
            returns = n_step_returns(
                rewards,
                ro.terminated,
                ro.truncated,
                ro.truncated_values,
                ro.bootstrap,
                a3c.gamma,
                lam=a3c.gae_lambda,
                values=values,
            )
            loss = a3c_loss(
                logits, values, ro.actions, returns, a3c.beta, a3c.value_coef, a3c.normalize_advantages
            )
            self._backward(loss.total, self.actor_critic, a3c.grad_clip)
        with self._phase("optimizer"):
            self._step(self.actor_critic, "actor_critic")
        self.counts.add(
            env_steps=t * b,
            updates=1,
            entropy_sum=float(loss.entropy.detach()) * b,
            entropy_steps=t * b,
            turns=int((ro.actions != FORWARD).sum()),
            policy_loss_sum=float(loss.policy.detach()),
            value_loss_sum=float(loss.value.detach()),
        )
        if self.icm is not None:
            self.counts.add(
                intrinsic_sum=float(r_i.sum()),
                intrinsic_steps=t * b,
                intrinsic_clipped=int((r_i >= icm_cfg.lambda_i * icm_cfg.intrinsic_clip).sum()),
                icm_inverse_loss_sum=float(loss_icm.inverse.detach()),
                icm_forward_loss_sum=float(loss_icm.forward.detach()),
            )

    def _apply(self, loss: torch.Tensor, local: torch.nn.Module, part: str, clip: float | None) -> None:
        """Backprop on the local copy, hand its gradients to the shared model, step."""
        self._backward(loss, local, clip)
        self._step(local, part)

    @staticmethod
    def _backward(loss: torch.Tensor, local: torch.nn.Module, clip: float | None) -> None:
        local.zero_grad(set_to_none=True)
        loss.backward()
        if clip is not None:
            torch.nn.utils.clip_grad_norm_(local.parameters(), clip)

    def _step(self, local: torch.nn.Module, part: str) -> None:
        self.shared.apply_gradients(part, [p.grad for p in local.parameters()])

    def sync(self) -> None:
        self.shared.pull(self.actor_critic, self.icm)

    def run(self) -> None:
        # Stop with the coordinator: also when it was killed and never set `stop`.
        while not self.shared.should_stop():
            self.train_once()

    def train_once(self) -> None:
        """One A3C iteration: pull the shared weights, collect a rollout, push an update."""
        self.switch_map_if_due()
        with self._phase("sync"):
            self.sync()
        self.update(self.collect())


def worker_process(rank: int, config: TrainConfig, shared: SharedTraining, seed: int) -> None:
    """Entry point of a worker process."""
    ignore_stop_signals()  # the coordinator handles Ctrl-C, SIGTERM, SIGHUP
    torch.set_num_threads(1)
    torch.manual_seed(seed)
    np.random.seed(seed % (2**32))
    try:
        Worker(rank, config, shared, seed).run()
    except Exception:
        traceback.print_exc()
        raise SystemExit(1) from None
