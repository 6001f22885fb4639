# A generic small differential-drive base with a 360-degree scanner at its centre: the
# simulator's 0.10 m disc (config/sim.yaml robot.radius), the paper's 180-degree 72-beam laser
# field of view being a subset of a 360-degree scan, and conservative limits. Copy it and put
# in your robot's values (its datasheet and its nav2 parameter file).
footprint: {radius: 0.10}
laser_mount: {x: 0.0, y: 0.0, yaw: 0.0}
scanner: {beams: 360, fov_deg: 360.0, range_min: 0.12, range_max: 7.0, rate_hz: 10.0}
limits:
  max_linear_velocity: 0.3
  max_angular_velocity: 2.0
  max_linear_acceleration: 1.0
  max_linear_deceleration: 1.0
  max_angular_acceleration: 2.0
  max_angular_deceleration: 2.0
