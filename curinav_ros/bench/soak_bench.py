"""`curinav bench soak`: sim_node and policy_node over localhost DDS for minutes.

sim_node runs in realtime mode at ``rate_hz`` (one scan per period) and
policy_node acts once per scan (``trigger:=scan``), each in its own process. A
monitor node in this process receives both the scans and the commands:
- late cycles: scan intervals longer than 1.5 periods; missed cycles: the
  scans the period promised and that never came;
- command latency: from a scan's arrival to the arrival of the command that
  answers it (both at the monitor: DDS both ways plus policy_node's callback);
  scans that got no command before the next scan count as unanswered;
- memory: VmRSS of both node processes every ``sample_s``; growth is the slope
  of a line fitted after the first fifth of the run (start-up allocations).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

LATE_FACTOR = 1.5  # a scan interval over this many periods is a late cycle


@dataclass
class SoakResult:
    minutes: float
    rate_hz: float
    scans: int
    expected_scans: int
    late_cycles: int
    commands: int
    unanswered_scans: int
    latency_ms: dict[str, float]  # p50, p99, p999, max
    rss_mb: dict[str, tuple[float, float]]  # node -> (RSS at the end, growth in MB per minute)


def rss_mb(pid: int) -> float:
    """Resident set size of ``pid`` in MB (0 when it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def growth_per_minute(times: list[float], values: list[float]) -> float:
    """Slope (per minute) of a line through the samples after the first fifth of the run."""
    t, v = np.asarray(times), np.asarray(values)
    keep = t >= t[0] + 0.2 * (t[-1] - t[0]) if t.size else t.astype(bool)
    if keep.sum() < 2:
        return float("nan")
    return float(np.polyfit(t[keep] / 60.0, v[keep], 1)[0])


def bench_soak(
    minutes: float, rate_hz: float = 10.0, domain_id: int = 61, sample_s: float = 5.0, log_dir: str = ""
) -> SoakResult:
    from geometry_msgs.msg import Twist
    from sensor_msgs.msg import LaserScan

    from curinav_ros.ros import qos
    from curinav_ros.ros.harness import Listener, NodeProcess

    logs = Path(log_dir or tempfile.mkdtemp(prefix="curinav_soak_"))
    listener = Listener("soak_monitor", domain_id)
    scan_times: list[float] = []
    latencies: list[float] = []
    answered = [True]  # the last scan got its command
    unanswered = [0]
    commands = [0]

    def on_scan(_: LaserScan) -> None:
        if not answered[0]:
            unanswered[0] += 1
        scan_times.append(time.monotonic())
        answered[0] = False

    def on_cmd(_: Twist) -> None:
        commands[0] += 1
        if scan_times and not answered[0]:
            latencies.append(time.monotonic() - scan_times[-1])
            answered[0] = True

    listener.node.create_subscription(LaserScan, "scan", on_scan, qos.SENSOR_READER)
    listener.node.create_subscription(Twist, "cmd_vel", on_cmd, qos.COMMAND)
    sim = NodeProcess("sim_node", {"mode": "realtime", "rate_hz": rate_hz}, domain_id, logs / "sim_node.log")
    policy = NodeProcess(
        "policy_node", {"trigger": "scan", "rate_hz": rate_hz}, domain_id, logs / "policy_node.log"
    )
    procs = {"sim_node": sim, "policy_node": policy}
    try:
        # Measure from the first command on: both nodes up and talking.
        if not listener.spin_until(lambda: bool(latencies), 120.0):
            raise RuntimeError(f"the nodes never exchanged a scan and a command; logs in {logs}")
        scan_times.clear()
        latencies.clear()
        unanswered[0] = commands[0] = 0
        t0 = time.monotonic()
        end = t0 + 60.0 * minutes
        samples: dict[str, list[float]] = {name: [] for name in procs}
        sample_times: list[float] = []
        next_sample = t0
        while (now := time.monotonic()) < end:
            if not all(p.alive() for p in procs.values()):
                dead = [name for name, p in procs.items() if not p.alive()]
                raise RuntimeError(f"{', '.join(dead)} exited during the soak; logs in {logs}")
            if now >= next_sample:
                sample_times.append(now - t0)
                for name, p in procs.items():
                    samples[name].append(rss_mb(p.proc.pid))
                next_sample += sample_s
            listener.executor.spin_once(timeout_sec=0.01)
    finally:
        for p in procs.values():
            p.stop()
        listener.close()
    gaps = np.diff(np.asarray(scan_times))
    lat_ms = 1e3 * np.asarray(latencies) if latencies else np.array([np.nan])
    return SoakResult(
        minutes=minutes,
        rate_hz=rate_hz,
        scans=len(scan_times),
        expected_scans=int(round(60.0 * minutes * rate_hz)),
        late_cycles=int((gaps > LATE_FACTOR / rate_hz).sum()),
        commands=commands[0],
        unanswered_scans=unanswered[0],
        latency_ms={
            "p50": float(np.percentile(lat_ms, 50)),
            "p99": float(np.percentile(lat_ms, 99)),
            "p999": float(np.percentile(lat_ms, 99.9)),
            "max": float(np.max(lat_ms)),
        },
        rss_mb={name: (vals[-1], growth_per_minute(sample_times, vals)) for name, vals in samples.items()},
    )
