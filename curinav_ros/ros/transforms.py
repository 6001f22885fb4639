"""TF behind a small interface: policy_node asks a ``TransformSource`` for the planar
transform ``goal frame -> odom_frame`` at a goal's stamp. ``Tf2TransformSource`` asks
tf2_ros (any ROS install; the pip wheels here have none); tests pass a fake."""

from __future__ import annotations

from typing import Any, Protocol

from curinav_ros.core.frames import FrameError, Pose2D, planar_transform


class TransformSource(Protocol):
    def lookup(self, target_frame: str, source_frame: str, stamp: tuple[int, int] | None) -> Pose2D:
        """T(target <- source) at ``stamp`` (sec, nanosec), the latest one for None;
        FrameError with the reason when there is none."""
        ...


class Tf2TransformSource:
    """tf2_ros.Buffer filled by a TransformListener on its own thread, so a lookup that
    waits up to ``timeout`` s for a transform does not block the TF subscription."""

    def __init__(self, node: Any, timeout: float, max_age: float = 0.0) -> None:
        import tf2_ros

        self.node = node
        self.timeout = float(timeout)
        self.max_age = float(max_age)  # > 0: a latest transform older than this counts as none
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer, node, spin_thread=True)

    def lookup(self, target_frame: str, source_frame: str, stamp: tuple[int, int] | None) -> Pose2D:
        from rclpy.duration import Duration
        from rclpy.time import Time

        clock_type = self.node.get_clock().clock_type
        when = Time(clock_type=clock_type) if stamp is None else Time(
            seconds=stamp[0], nanoseconds=stamp[1], clock_type=clock_type
        )
        at = "the latest time" if stamp is None else f"t = {stamp[0] + stamp[1] * 1e-9:.3f} s"
        try:
            t = self.buffer.lookup_transform(
                target_frame, source_frame, when, timeout=Duration(seconds=self.timeout)
            )
        except Exception as exc:  # tf2's Lookup/Connectivity/Extrapolation/Timeout errors and kin
            raise FrameError(
                f"TF has no transform {source_frame} -> {target_frame} at {at} ({type(exc).__name__}: {exc})"
            ) from None
        static = (t.header.stamp.sec, t.header.stamp.nanosec) == (0, 0)  # a chain of static transforms
        if stamp is None and self.max_age > 0.0 and not static:
            taken = Time.from_msg(t.header.stamp, clock_type=clock_type)
            age = (self.node.get_clock().now() - taken).nanoseconds
            if age * 1e-9 > self.max_age:  # tf2 keeps answering with the last one it got
                raise FrameError(
                    f"the latest transform {source_frame} -> {target_frame} is {age * 1e-9:.1f} s old"
                )
        tr, q = t.transform.translation, t.transform.rotation
        return planar_transform((tr.x, tr.y, tr.z), (q.x, q.y, q.z, q.w))


def make_transform_source(
    node: Any, timeout: float, max_age: float = 0.0
) -> tuple[TransformSource | None, str]:
    """A tf2_ros source, or (None, why not) when tf2_ros is not importable."""
    try:
        import tf2_ros  # noqa: F401
    except ImportError as exc:
        return None, f"tf2_ros is not importable ({exc})"
    return Tf2TransformSource(node, timeout, max_age), ""
