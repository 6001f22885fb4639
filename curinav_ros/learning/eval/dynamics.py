"""Evaluation in continuous time (``curinav evaluate --dynamics PROFILE``): the
closed loop of policy_node on a simulated base, vectorized over the episodes of
a set and faster than real time.

Per robot, as policy_node runs it with ``robot:=PROFILE``: decisions at the
profile's derived rate (or ``rate_hz``) by a ``runtime.Navigator`` (the node's
decision path: mount re-projection, scan adapter, observation, arrival check,
action to velocity) on the latest scan of the profile's scanner and the
odometry pose, the policy's forward passes batched over the robots; a decision
within ``goal_tolerance`` of the goal (on odometry) is a zero command from then
on; a control loop (``core/control.py``, the same
``MotionController`` policy_node publishes from) ramps each decision's velocity
at ``control_rate_hz`` and passes it through the safety shield on the latest
scan. The base (``core/continuous.py``) follows within the profile's limits at
a 10 ms physics step, with the dynamics' latency and odometry errors; an episode
ends when the true centre is within the task's goal radius (success), when the
footprint touches a wall (collision) or after max_steps decisions' time
(timeout). A start pose where the profile's body is already in a wall (an
episode drawn for the smaller body the policy was trained with) ends at once;
it is counted as a failure and reported apart, not as a collision.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from curinav_ros.core.config import SimConfig
from curinav_ros.core.continuous import ContinuousSim, DynamicsConfig
from curinav_ros.core.control import MotionController
from curinav_ros.core.frames import Pose2D, goal_in_frame
from curinav_ros.core.maps import OccupancyMap
from curinav_ros.core.robots import RobotProfile
from curinav_ros.core.scan_adapter import ScanError
from curinav_ros.core.shield import SafetyShield
from curinav_ros.core.sim import distance_scaled_cap
from curinav_ros.core.task import Episode, spl
from curinav_ros.learning.eval.episodes import map_source
from curinav_ros.runtime.navigator import Navigator

TIME_EPS = 1e-9  # s: a timer due at t fires at the physics step that reaches t


@dataclass(frozen=True)
class LoopSettings:
    """policy_node's settings the loop runs with (its parameter defaults)."""

    control_rate_hz: float = 20.0  # policy_node control_rate_hz
    rate_hz: float = 0.0  # policy_node rate_hz: 0 = the profile's derived rate
    safety: bool = True  # policy_node safety
    goal_tolerance: float = 0.0  # policy_node goal_tolerance; 0 = the model's task.goal_radius
    # False: the goal is given in odom, so odometry error moves it with the robot's belief.
    # True: it is given in a map frame that localization keeps exact, and re-expressed in odom
    # at each decision, as policy_node does for a goal in another frame through TF.
    goal_in_map: bool = False


@dataclass
class DynamicsResult:
    map: str
    success: np.ndarray
    collision: np.ndarray
    timeout: np.ndarray
    time_s: np.ndarray  # episode duration (simulated s)
    path_length: np.ndarray  # m driven (true path)
    geodesic: np.ndarray
    interventions: np.ndarray  # shield interventions (control periods it changed) per episode
    decision_rate_hz: float = 0.0
    sim_seconds: float = 0.0  # robot-seconds simulated (sum of the episodes' durations)
    extra: dict[str, float] = field(default_factory=dict)
    bad_scans: np.ndarray | None = None  # decisions held (zero command) for a scan with no usable reading
    # episodes whose start pose puts the body in a wall: ended at once, failures, not collisions
    start_in_wall: np.ndarray | None = None

    def summary(self) -> dict[str, float]:
        ok = self.success
        return {
            "episodes": int(ok.size),
            "success_pct": 100.0 * float(ok.mean()),
            "collision_pct": 100.0 * float(self.collision.mean()),
            "timeout_pct": 100.0 * float(self.timeout.mean()),
            "spl_pct": 100.0 * spl(ok, self.geodesic, self.path_length),
            "time_to_goal_s": float(self.time_s[ok].mean()) if ok.any() else math.nan,
            "mean_speed_mps": float(self.path_length.sum() / max(self.time_s.sum(), TIME_EPS)),
            "interventions_per_episode": float(self.interventions.mean()),
        }

    @classmethod
    def merged(cls, name: str, results: list[DynamicsResult]) -> DynamicsResult:
        """The episodes of several results as one (a suite's summary row)."""
        arrays = ("success", "collision", "timeout", "time_s", "path_length", "geodesic", "interventions")
        return cls(
            map=name, **{k: np.concatenate([getattr(r, k) for r in results]) for k in arrays},
            decision_rate_hz=results[0].decision_rate_hz, sim_seconds=sum(r.sim_seconds for r in results),
            start_in_wall=np.concatenate([r.start_in_wall if r.start_in_wall is not None
                                          else np.zeros(r.success.size, dtype=bool) for r in results]),
        )  # fmt: skip


def evaluate_dynamics(
    model: Any,
    sim_config: SimConfig,
    map_: str | OccupancyMap,
    episodes: list[Episode],
    profile: RobotProfile,
    dynamics: DynamicsConfig | None = None,
    loop: LoopSettings | None = None,
    geodesic: np.ndarray | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> DynamicsResult:
    """Every episode of ``episodes`` in continuous time, all at once (greedy policy).
    ``model``: a runtime policy (torch or ONNX) or a torch ActorCritic."""
    from curinav_ros.learning.eval.evaluation import as_policy

    dynamics = dynamics or DynamicsConfig()
    loop = loop or LoopSettings()
    policy = as_policy(model, sim_config)
    n = len(episodes)
    steps = sim_config.robot
    rate = loop.rate_hz or profile.max_decision_rate(steps)
    if loop.rate_hz:
        profile.check_rate(loop.rate_hz, steps)
    sim = ContinuousSim(map_source(map_), n, sim_config, replace(dynamics, decision_rate_hz=rate), profile,
                        max_time_s=sim_config.task.max_steps_eval / rate)  # fmt: skip
    for i, ep in enumerate(episodes):
        sim.set_episode(i, ep)
    if geodesic is None:
        from curinav_ros.learning.eval.evaluation import geodesic_distances

        geodesic = geodesic_distances(sim, episodes)  # type: ignore[arg-type]
    task = sim_config.task
    if task.step_cap_per_geodesic > 0.0:  # --max-steps auto: each episode's cap from its geodesic
        sim.time_cap[:] = [
            distance_scaled_cap(task.max_steps_eval, task.step_cap_per_geodesic, float(g), steps.forward_step)
            / rate
            for g in geodesic
        ]
    scanner = profile.scanner
    # one Navigator per robot (its own scan adapter memory) around the one policy, as policy_node
    # makes it with robot:=PROFILE
    navigators = [
        Navigator(policy, laser_mount=profile.laser_mount,
                  below_min_is_obstacle=scanner.below_min_is_obstacle,
                  goal_tolerance=loop.goal_tolerance or None, reset_on_new_goal=False)
        for _ in range(n)
    ]  # fmt: skip
    controllers = [
        MotionController(profile.limits, loop.control_rate_hz,
                         SafetyShield(profile.footprint, profile.limits) if loop.safety else None)
        for _ in range(n)
    ]  # fmt: skip
    velocity = navigators[0].velocities(rate)
    g = sim.geometry
    fields = (g.angle_min, g.angle_increment, scanner.range_min, sim.range_max)
    state = policy.initial_batch_state(n)
    stopped = np.zeros(n, dtype=bool)  # goal reached on odometry: zero commands from then on
    readings: list[np.ndarray] = [np.zeros(0)] * n
    seen_scans = 0
    next_decision = next_control = 0.0
    decision_dt, control_dt = 1.0 / rate, 1.0 / loop.control_rate_hz
    result_time = np.zeros(n)
    ended = np.zeros(n, dtype=bool)
    bad_scans = np.zeros(n, dtype=np.int64)  # decisions held for a scan with no usable reading
    while not ended.all():
        if sim.scan_count != seen_scans:  # each robot's node gets its scan
            seen_scans = sim.scan_count
            for i in np.flatnonzero(~sim.done).tolist():
                readings[i] = sim.readings(i)
                controllers[i].set_scan(readings[i], g.angle_min, g.angle_increment, scanner.range_min,
                                        scanner.range_max, profile.laser_mount)  # fmt: skip
        if seen_scans and sim.time >= next_decision - TIME_EPS:
            next_decision += decision_dt
            rows, obs = [], []
            for i in np.flatnonzero(~sim.done).tolist():
                pose, goal = sim.odom[i], sim.goal[i]
                if loop.goal_in_map:
                    goal = goal_in_odom(sim.pose[i], pose, goal)
                if stopped[i] or navigators[i].reached(pose, goal):
                    stopped[i] = True
                    controllers[i].decide(0.0, 0.0)
                    continue
                try:
                    ob = navigators[i].observation(readings[i], *fields, pose, goal, angle_max=g.angle_max)
                except ScanError:  # as policy_node: a zero command for a scan it cannot use
                    controllers[i].decide(0.0, 0.0)
                    bad_scans[i] += 1
                    continue
                obs.append(ob)
                rows.append(i)
            if rows:
                idx = np.asarray(rows, dtype=np.int64)
                logits, _, sub = policy.forward_batch(np.stack(obs), policy.select_state(state, idx))
                policy.assign_state(state, idx, sub)
                for i, action in zip(rows, np.argmax(logits, axis=1).tolist(), strict=True):
                    controllers[i].decide(*velocity[int(action)])
        if sim.time >= next_control - TIME_EPS:
            next_control += control_dt
            for i in np.flatnonzero(~sim.done).tolist():
                command = controllers[i].tick()
                sim.command(command.linear, command.angular, [i])
        sim.physics_step()
        finished = sim.done & ~ended
        if finished.any():
            result_time[finished] = sim.elapsed()[finished]
            ended |= finished
            if progress is not None:
                progress(int(ended.sum()), n)
    interventions = np.array([c.interventions for c in controllers], dtype=np.int64)
    # a body that starts in a wall did not collide: the episode was drawn for another body
    return DynamicsResult(
        map=str(map_), success=sim.reached.copy(), collision=sim.collided & ~sim.start_in_wall,
        timeout=sim.timed_out.copy(), time_s=result_time, path_length=sim.driven.copy(),
        geodesic=np.asarray(geodesic, dtype=np.float64), interventions=interventions,
        decision_rate_hz=rate, sim_seconds=float(result_time.sum()), bad_scans=bad_scans,
        start_in_wall=sim.start_in_wall.copy(),
    )  # fmt: skip


DYNAMICS_FIELDS = ["map", "episodes", "success_pct", "spl_pct", "collision_pct", "timeout_pct",
                   "time_to_goal_s", "mean_speed_mps", "interventions_per_episode"]  # fmt: skip


@dataclass
class DynamicsReport:
    checkpoint: str
    profile: str
    decision_rate_hz: float
    loop: LoopSettings
    dynamics: DynamicsConfig
    max_steps: int
    rows: list[dict[str, float | str]] = field(default_factory=list)
    wall_s: float = 0.0
    sim_seconds: float = 0.0
    step_cap_per_geodesic: float = 0.0  # k of the distance-scaled cap (--max-steps auto), 0 = fixed
    # map -> (decisions, episodes) held for a scan with no usable reading (none: not in the report)
    bad_scans: dict[str, tuple[int, int]] = field(default_factory=dict)
    # map -> (episodes that start with the body in a wall, episodes) (none: not in the report)
    start_in_wall: dict[str, tuple[int, int]] = field(default_factory=dict)
    goal_distance: tuple[float, float] | None = None  # m, the episodes' geodesic range

    def markdown(self) -> str:
        lp, d = self.loop, self.dynamics
        shield = "shield on" if lp.safety else "shield off"
        head = (
            f"Checkpoint `{self.checkpoint}` in continuous time, robot profile `{self.profile}`: "
            f"decisions at {self.decision_rate_hz:.3g} Hz, commands ramped at {lp.control_rate_hz:g} Hz, "
            f"{shield}; physics every {d.physics_dt * 1e3:g} ms, command latency {d.latency_s:g} s"
            + (", rotating scan" if d.rotating_scan else "")
            + (f"; odometry errors {odometry_text(d)}" if odometry_errors(d) else "")
            + ("; goal in a map frame kept exact (re-expressed in odom at each decision)"
               if lp.goal_in_map else "")
            + (f"; episodes with geodesic start-goal distances in [{self.goal_distance[0]:g}, "
               f"{self.goal_distance[1]:g}] m" if self.goal_distance is not None else "")
            + f"; an episode times out after {self.cap_text()}. Time to goal: mean over successful "
            f"episodes; mean speed: driven distance / time over all episodes; interventions: control "
            f"periods the shield changed, per episode.\n\n"
        )
        lines = [
            "| Map | Episodes | Success (%) | SPL (%) | Collision (%) | Timeout (%) | Time to goal (s) "
            "| Mean speed (m/s) | Interventions / episode |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for r in self.rows:
            lines.append(
                f"| {r['map']} | {r['episodes']} | {r['success_pct']:.1f} | {r['spl_pct']:.1f} | "
                f"{r['collision_pct']:.1f} | {r['timeout_pct']:.1f} | {r['time_to_goal_s']:.1f} | "
                f"{r['mean_speed_mps']:.3f} | {r['interventions_per_episode']:.1f} |"
            )
        if self.bad_scans:
            held = "; ".join(f"{m}: {d} in {e} episodes" for m, (d, e) in self.bad_scans.items())
            lines.append(
                "\nDecisions held with a zero command for a scan with no usable reading in the model's "
                f"field of view (as policy_node does): {held}."
            )
        if self.start_in_wall:
            blocked = "; ".join(f"{m}: {k} of {e}" for m, (k, e) in self.start_in_wall.items())
            lines.append(
                "\nEpisodes whose start pose puts this robot's body in a wall (drawn for the smaller "
                f"body the policy was trained with): {blocked}. They end at once and count as failures, "
                "not as collisions."
            )
        tail = (
            f"\n\n{self.sim_seconds:.0f} robot-seconds simulated in {self.wall_s:.0f} s wall "
            f"({self.sim_seconds / max(self.wall_s, TIME_EPS):.1f} x real time)."
        )
        return head + "\n".join(lines) + tail

    def cap_text(self) -> str:
        if self.step_cap_per_geodesic > 0:
            return (f"max({self.max_steps}, ceil({self.step_cap_per_geodesic:g} x geodesic / forward step)) "
                    f"decisions' time at {self.decision_rate_hz:.3g} Hz")  # fmt: skip
        return f"{self.max_steps} decisions ({self.max_steps / self.decision_rate_hz:.1f} s)"

    def to_dict(self) -> dict[str, object]:
        extra: dict[str, object] = {}
        if self.step_cap_per_geodesic > 0:
            extra["step_cap_per_geodesic"] = self.step_cap_per_geodesic
        if self.goal_distance is not None:
            extra["goal_distance_m"] = list(self.goal_distance)
        if self.start_in_wall:
            extra["start_in_wall"] = {m: list(v) for m, v in self.start_in_wall.items()}
        extra.update(odometry_errors(self.dynamics))  # exact odometry: no key (earlier reports unchanged)
        if self.loop.goal_in_map:
            extra["goal_in_map"] = True
        return {
            "checkpoint": self.checkpoint, "profile": self.profile, "decision_rate_hz": self.decision_rate_hz,
            "control_rate_hz": self.loop.control_rate_hz, "safety": self.loop.safety,
            "physics_dt": self.dynamics.physics_dt, "latency_s": self.dynamics.latency_s,
            "rotating_scan": self.dynamics.rotating_scan, "max_steps": self.max_steps,
            **extra, "maps": [{k: r[k] for k in DYNAMICS_FIELDS} for r in self.rows],
            "wall_s": self.wall_s, "sim_seconds": self.sim_seconds,
        }  # fmt: skip


def goal_in_odom(true_pose: np.ndarray, odom_pose: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """A goal known in the true (map) frame, in the odometry frame: moved by T(odom <- map) =
    odom pose ∘ true pose⁻¹, the transform an exact localization gives TF, through
    ``core/frames.goal_in_frame`` as policy_node moves a goal from another frame."""
    odom_from_map = Pose2D(*map(float, odom_pose)).compose(Pose2D(*map(float, true_pose)).inverse())
    return np.array(goal_in_frame((goal[0], goal[1]), "map", "odom", odom_from_map))


ODOMETRY_FIELDS = ("odom_scale_linear", "odom_scale_angular", "odom_yaw_drift",
                   "odom_noise_linear", "odom_noise_angular")  # fmt: skip


def odometry_errors(d: DynamicsConfig) -> dict[str, float]:
    """The odometry error settings of ``d`` that are not zero (exact odometry: none)."""
    return {k: getattr(d, k) for k in ODOMETRY_FIELDS if getattr(d, k)}


def odometry_text(d: DynamicsConfig) -> str:
    return ", ".join(f"{k.removeprefix('odom_')} {v:g}" for k, v in odometry_errors(d).items())


def evaluate_checkpoint_dynamics(
    checkpoint: str,
    maps: list[str],
    profile_name: str,
    episodes: int = 300,
    dynamics: DynamicsConfig | None = None,
    loop: LoopSettings | None = None,
    max_steps: int | str | None = None,
    progress: Callable[[str, int, int, int, int], None] | None = None,
    goal_distance: tuple[float, float] | None = None,
) -> DynamicsReport:
    """``evaluate_dynamics`` of ``checkpoint`` on the episodes of ``curinav evaluate``
    (each map's fixed test set, or with ``goal_distance`` its fixed set in that geodesic
    range); ``max_steps``: the decisions an episode may last (default: the checkpoint's
    evaluation cap; "auto": the distance-scaled cap, as in the step mode)."""
    import time

    from curinav_ros.core.robots import load_profile
    from curinav_ros.learning.eval.episodes import expand, stored_geodesics, suite_rows
    from curinav_ros.learning.eval.report import evaluation_config, evaluation_episodes, load_model

    if episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {episodes}")
    profile = load_profile(profile_name)
    model, _ = load_model(checkpoint)  # a ValueError naming the file and the reason
    sim = evaluation_config(model.sim_config, max_steps)
    loop = loop or LoopSettings()
    dynamics = dynamics or DynamicsConfig()
    rate = loop.rate_hz or profile.max_decision_rate(sim.robot)
    report = DynamicsReport(str(checkpoint), profile.name, rate, loop, dynamics, sim.task.max_steps_eval,
                            step_cap_per_geodesic=sim.task.step_cap_per_geodesic, goal_distance=goal_distance)
    names = expand(list(maps))
    results: list[tuple[str, DynamicsResult]] = []
    start = time.monotonic()
    for k, name in enumerate(names):
        test_set = evaluation_episodes(name, episodes, goal_distance)

        def step_progress(done: int, total: int, name: str = name, k: int = k) -> None:
            if progress is not None:
                progress(name, k, len(names), done, total)

        result = evaluate_dynamics(model, sim, name, test_set, profile, dynamics, loop,
                                   stored_geodesics(name, test_set), step_progress)  # fmt: skip
        report.rows.append({"map": name, **result.summary()})
        report.sim_seconds += result.sim_seconds
        if result.start_in_wall is not None and result.start_in_wall.any():
            report.start_in_wall[name] = (int(result.start_in_wall.sum()), int(result.start_in_wall.size))
        if result.bad_scans is not None and result.bad_scans.any():
            report.bad_scans[name] = (int(result.bad_scans.sum()), int((result.bad_scans > 0).sum()))
        results.append((name, result))
    # the held-out suite's families and the whole suite, as in the step mode's report
    for label, merged in suite_rows(results, DynamicsResult.merged):
        report.rows.append({"map": label, **merged.summary()})
    report.wall_s = time.monotonic() - start
    return report
