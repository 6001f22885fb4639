"""Offline replay of a rosbag2 bag through policy_node's own callbacks (``curinav replay``).

A :class:`~curinav_ros.ros.policy_node.PolicyNode` is built in this process in
a context of its own and never spun: the bag's goal, odometry and scan
messages go, in log-time order, into its ``_on_goal`` / ``_on_odom`` /
``_on_scan`` callbacks (``trigger:=scan``: it acts once per new scan whose
odometry is in), with the node's clock replaced by the bag's log time, so the
staleness checks see the recording's timing. Its command publisher is replaced
by a list, so every command it would have sent is kept with the action
probabilities and value behind it. Each such command is compared with the
first recorded command after it (before its next one).

The node's DDS participant joins nobody's graph unless asked: by default it is on a
domain leased for the replay (:func:`~curinav_ros.ros.domains.lease_domains`: none of its
ports bound on this host) with automatic discovery off, so no participant anywhere
discovers it, and a live robot's graph (ROS's default domain 0, or ``$ROS_DOMAIN_ID``)
never sees its command publisher. ``domain=N`` puts it on domain N with localhost-only
discovery instead.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from curinav_ros.ros import messages as m
from curinav_ros.ros.bag import BagError, bag_topics, read_messages
from curinav_ros.ros.domains import DomainError, check_domain, lease_domains

ACTIONS = ("forward", "left", "right", "stop")


def command_class(linear: float, angular: float, eps: float = 1e-6) -> str:
    """``forward`` / ``left`` / ``right`` / ``stop`` of a velocity command (the turn wins)."""
    if angular > eps:
        return "left"
    if angular < -eps:
        return "right"
    if linear > eps:
        return "forward"
    return "stop"


@dataclass
class Decision:
    """One command the node would have sent, and the recorded command it is compared with."""

    t: float  # bag log time (s)
    x: float
    y: float
    linear: float
    angular: float
    reason: str  # "" = the policy chose it; else why the command is zero
    probs: tuple[float, ...] = ()
    value: float = math.nan
    recorded: tuple[float, float] | None = None

    @property
    def action(self) -> str:
        return command_class(self.linear, self.angular)

    @property
    def recorded_action(self) -> str | None:
        return None if self.recorded is None else command_class(*self.recorded)


@dataclass
class ReplayResult:
    bag: str
    model: str
    topics: dict[str, str]  # role -> topic used
    scans: int = 0
    recorded_commands: int = 0
    decisions: list[Decision] = field(default_factory=list)
    # (t, x, y) of the odometry; (t, nan, nan) where a new goal begins
    path: list[tuple[float, float, float]] = field(default_factory=list)
    goals: list[tuple[float, float]] = field(default_factory=list)
    grid: Any = None  # the bag's OccupancyGrid, if any
    domain: int = -1  # the DDS domain of the replay's node
    discovery: str = ""  # its ROS_AUTOMATIC_DISCOVERY_RANGE: OFF (private) or LOCALHOST

    @property
    def compared(self) -> list[Decision]:
        return [d for d in self.decisions if d.recorded is not None]

    @property
    def agreement_pct(self) -> float:
        compared = self.compared
        if not compared:
            return math.nan
        return 100.0 * sum(d.action == d.recorded_action for d in compared) / len(compared)

    def counts(self, recorded: bool = False) -> dict[str, int]:
        seen = [d.recorded_action if recorded else d.action for d in self.decisions]
        return {a: sum(s == a for s in seen) for a in ACTIONS}

    def summary(self, max_differences: int = 10) -> str:
        """The counts, the agreement, both action distributions and the first differences."""
        compared = self.compared
        mine, theirs = self.counts(), self.counts(recorded=True)
        agreement = f"{self.agreement_pct:.1f} %" if compared else "- (no recorded command to compare)"
        policy = sum(1 for d in self.decisions if not d.reason)
        differ = [d for d in compared if d.action != d.recorded_action]
        lines = [
            f"  t {d.t:.3f} s at ({d.x:.2f}, {d.y:.2f}): replayed {d.action}, recorded {d.recorded_action}"
            for d in differ[:max_differences]
        ]
        if len(differ) > max_differences:
            lines.append(f"  ... {len(differ) - max_differences} more")
        return "\n".join(
            [
                f"replay {self.bag}: model {self.model}",
                "topics: " + ", ".join(f"{k} {v}" for k, v in self.topics.items()),
                f"{self.scans} scans, {len(self.decisions)} commands ({policy} chosen by the policy), "
                f"{self.recorded_commands} recorded commands",
                f"agreement with the recorded commands: {agreement} of {len(compared)} compared",
                "replayed actions: " + ", ".join(f"{a} {mine[a]}" for a in ACTIONS),
                "recorded actions: " + ", ".join(f"{a} {theirs[a]}" for a in ACTIONS),
                *([f"{len(differ)} different commands:"] + lines if differ else []),
            ]
        )


class _Capture:
    """Stands in for a publisher: keeps what would have been published."""

    def __init__(self) -> None:
        self.sent: list[Any] = []

    def publish(self, msg: Any) -> None:
        self.sent.append(msg)


def _pick(topics: dict[str, str], given: str | None, default: str, role: str, required: bool) -> str | None:
    names = [given] if given else [default]
    for name in list(names):
        if not name.startswith("/"):
            names.append("/" + name)
    for name in names:
        if name in topics:
            return name
    if required or given:
        have = ", ".join(f"{t} ({ty})" for t, ty in sorted(topics.items())) or "none"
        raise BagError(f"the bag has no {role} topic {names[0]!r} (its topics: {have})")
    return None


def replay_bag(
    bag: str | Path,
    model: str = "",
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    goal_topic: str | None = None,
    cmd_topic: str | None = None,
    goal: Sequence[float] | None = None,
    params: dict[str, Any] | None = None,
    domain: int | None = None,
) -> ReplayResult:
    """Run policy_node's callbacks on the bag's messages; BagError when the bag does not fit.

    ``goal``: (x, y) in the odometry frame, for bags without a goal topic (it replaces the
    bag's goals). ``params``: further policy_node parameters (e.g. ``below_min_is_obstacle``).
    ``domain``: None, a private domain with discovery off; N, domain N (localhost discovery).
    """
    import rclpy
    from rclpy.parameter import Parameter

    from curinav_ros.ros.params import StartupError
    from curinav_ros.ros.policy_node import PolicyNode

    topics = bag_topics(bag)
    scan = _pick(topics, scan_topic, "/scan", "scan", True)
    odom = _pick(topics, odom_topic, "/odom", "odometry", True)
    cmd = _pick(topics, cmd_topic, "/cmd_vel", "command", False)
    goal_t = None if goal is not None else _pick(topics, goal_topic, "/goal_pose", "goal", False)
    if goal is None and goal_t is None:
        raise BagError(
            f"the bag has no goal topic {goal_topic or '/goal_pose'!r}: give the goal with --goal X Y "
            "(odometry frame)"
        )
    for role, name, want in (("scan", scan, ("sensor_msgs/msg/LaserScan",)),
                             ("odometry", odom, ("nav_msgs/msg/Odometry",)),
                             ("goal", goal_t, ("geometry_msgs/msg/PoseStamped",)),
                             ("command", cmd, ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"))):
        if name is not None and topics[name] not in want:
            raise BagError(f"{role} topic {name} is {topics[name]}, not {' or '.join(want)}")
    used = {"scan": scan, "odom": odom, "goal": goal_t or "--goal", "cmd_vel": cmd or "-"}
    wanted = {t for t in (scan, odom, goal_t, cmd) if t}
    if "/map" in topics and topics["/map"] == "nav_msgs/msg/OccupancyGrid":
        wanted.add("/map")

    try:
        lease = lease_domains(1) if domain is None else None
        domain_id = lease.domains[0] if lease is not None else check_domain(domain)
    except DomainError as exc:
        raise BagError(f"replay: {exc}") from None
    discovery = "OFF" if domain is None else "LOCALHOST"
    context = rclpy.Context()
    saved = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = discovery  # read when the context starts
    try:
        rclpy.init(context=context, domain_id=domain_id)
    finally:
        if saved is None:
            os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = saved
    node = None
    try:
        overrides = [Parameter("model", value=model), Parameter("trigger", value="scan")]
        overrides += [Parameter(k, value=v) for k, v in (params or {}).items()]
        try:
            node = PolicyNode(context=context, parameter_overrides=overrides)
        except StartupError as exc:
            raise BagError(str(exc)) from None
        node.transforms, node.no_tf_reason = None, "an offline replay has no TF"
        clock = [0.0]
        node._now = lambda: clock[0]
        node.cmd_pub, node.state_pub = _Capture(), _Capture()
        result = ReplayResult(str(bag), node.policy.source, used, domain=domain_id, discovery=discovery)
        if goal is not None:
            node._on_goal(m.make_goal(float(goal[0]), float(goal[1]), m.to_stamp(0.0), node.p["odom_frame"]))
            result.goals.append((float(goal[0]), float(goal[1])))
        n_cmds = n_states = 0
        pending: Decision | None = None  # the latest decision without its recorded command
        for topic, t_ns, msg in read_messages(bag, wanted):
            clock[0] = t_ns * 1e-9
            if topic == "/map" and topic not in (scan, odom, goal_t, cmd):
                result.grid = msg
                continue
            if topic == cmd:
                result.recorded_commands += 1
                if pending is not None:
                    try:
                        pending.recorded = m.twist_values(msg)
                    except m.MessageError:
                        pass
                    pending = None
                continue
            if topic == goal_t:
                node._on_goal(msg)
                if node.goal is not None and (not result.goals or result.goals[-1] != node.goal):
                    result.goals.append(node.goal)
                    if result.path:  # a new episode: break the drawn path (a simulator resets)
                        result.path.append((clock[0], math.nan, math.nan))
            elif topic == odom:
                node._on_odom(msg)
                if node.pose is not None:
                    result.path.append((clock[0], float(node.pose[0]), float(node.pose[1])))
            else:
                result.scans += 1
                node._on_scan(msg)
            for sent in node.cmd_pub.sent[n_cmds:]:
                linear, angular = m.twist_values(sent)
                reason = node.last_reason
                pose = node.pose if node.pose is not None else (math.nan, math.nan)
                d = Decision(clock[0], float(pose[0]), float(pose[1]), linear, angular, reason)
                if not reason and len(node.state_pub.sent) > n_states:
                    values = list(node.state_pub.sent[-1].data)
                    d.probs, d.value = tuple(values[:-1]), values[-1]
                result.decisions.append(d)
                pending = d
            n_cmds, n_states = len(node.cmd_pub.sent), len(node.state_pub.sent)
        return result
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        if lease is not None:
            lease.release()


def plot_replay(result: ReplayResult, out: str | Path, dpi: int = 110) -> Path:
    """The odometry path, the goals, and where the replayed command differs from the recorded one."""
    from curinav_ros.viz import pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 6))
    if result.grid is not None:
        g = result.grid
        cells = np.frombuffer(bytes(g.data), dtype=np.int8).reshape(g.info.height, g.info.width)
        res, ox, oy = g.info.resolution, g.info.origin.position.x, g.info.origin.position.y
        image = np.where(cells > 50, 0.15, np.where(cells < 0, 0.7, 1.0))
        extent = (ox, ox + g.info.width * res, oy, oy + g.info.height * res)
        ax.imshow(image, cmap="gray", vmin=0, vmax=1, origin="lower", extent=extent, interpolation="nearest")
    if result.path:
        xy = np.array([(x, y) for _, x, y in result.path])
        ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:blue", lw=1.0, label="odometry path")
    agree = [d for d in result.compared if d.action == d.recorded_action]
    differ = [d for d in result.compared if d.action != d.recorded_action]
    if agree:
        ax.plot([d.x for d in agree], [d.y for d in agree], ".", color="tab:green", ms=3, label="same")
    if differ:
        ax.plot([d.x for d in differ], [d.y for d in differ], "x", color="tab:red", ms=6, label="different")
    for gx, gy in result.goals:
        ax.plot(gx, gy, "*", color="gold", ms=12, mec="k", mew=0.5)
    ax.plot([], [], "*", color="gold", mec="k", label="goal")
    agreement = f"{result.agreement_pct:.1f} %" if result.compared else "-"
    ax.set_title(f"{Path(result.bag).name}: agreement {agreement} of {len(result.compared)}", fontsize=9)
    ax.set_xlabel("x (m, odometry frame)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, out, dpi)


def write_csv(result: ReplayResult, out: str | Path) -> Path:
    """One row per replayed command: time, pose, command, reason, probabilities, value, recorded."""
    import csv
    import io

    from curinav_ros.core.files import atomic_write_bytes

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["t", "x", "y", "linear", "angular", "action", "reason", "p_forward", "p_left", "p_right",
                "value", "recorded_linear", "recorded_angular", "recorded_action"])
    for d in result.decisions:
        probs = list(d.probs) + [""] * (3 - len(d.probs))
        rec = d.recorded or ("", "")
        w.writerow([f"{d.t:.9f}", d.x, d.y, d.linear, d.angular, d.action, d.reason, *probs,
                    "" if math.isnan(d.value) else d.value, *rec, d.recorded_action or ""])
    atomic_write_bytes(Path(out), lambda f: f.write(buf.getvalue().encode()))
    return Path(out)
