"""QoS profiles of the nodes' topics, chosen on purpose.

- Scans: ``qos_profile_sensor_data`` (best effort, keep last 5): a late scan is
  worthless, and a best-effort reader matches every scanner driver.
- Odometry: published reliable (what RViz and most tools expect); read best
  effort, which matches both reliable and best-effort robot drivers.
- ``/map`` and the episode goal: reliable + transient local, depth 1, so a
  node (or RViz) that starts late still gets the current map and goal.
- Goals are also read through a second, volatile reader: RViz's "2D Goal
  Pose" tool publishes volatile, which a transient-local reader would not match.
- Markers: reliable, depth 5 (RViz's default reader is reliable).
- Commands and episode outcomes: reliable, volatile; one lost command would
  stall the lockstep simulator, and every outcome must reach the demo.
"""

from __future__ import annotations

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

SCAN = qos_profile_sensor_data
SENSOR_READER = qos_profile_sensor_data
ODOM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
GOAL_LIVE = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)
EPISODE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)
MARKERS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5, reliability=ReliabilityPolicy.RELIABLE)
POLICY_STATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE)

DESCRIPTIONS = {
    "SCAN": "sensor data (best effort, depth 5)",
    "SENSOR_READER": "sensor data (best effort, depth 5)",
    "ODOM": "reliable, depth 10",
    "LATCHED": "reliable, transient local, depth 1",
    "GOAL_LIVE": "reliable, volatile, depth 10",
    "COMMAND": "reliable, depth 10",
    "EPISODE": "reliable, depth 100",
    "MARKERS": "reliable, depth 5",
    "POLICY_STATE": "reliable, depth 10",
    "CLOCK": "reliable, depth 1",
}
