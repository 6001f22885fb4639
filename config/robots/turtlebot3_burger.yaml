# ROBOTIS TurtleBot3 Burger. Sources:
# - velocities and size: ROBOTIS e-Manual, TurtleBot3 "Specifications" (max translational
#   velocity 0.22 m/s, max rotational velocity 2.84 rad/s; L x W x H 138 x 178 x 192 mm);
# - body and laser placement: turtlebot3_simulations, turtlebot3_gazebo/models/turtlebot3_burger/
#   model.sdf (base collision box centred at x = -0.032 m in base_link, wheels at y = +-0.08 m,
#   lidar_joint base_link -> base_scan at (-0.032, 0, 0.171), LDS-01 360 samples, 0.12-3.5 m, 5 Hz);
# - accelerations: turtlebot3_navigation2/param/jazzy/burger.yaml, the DWB controller's
#   acc_lim_x 3.0 (there "a high threshold for a TurtleBot3 issue"; 2.5 is nav2's default),
#   decel_lim_x -2.5, acc_lim_theta 3.2, decel_lim_theta -3.2.
footprint:
  # the spec's 138 x 178 mm around the base's centre at x = -0.032 m
  polygon: [[0.037, 0.089], [-0.101, 0.089], [-0.101, -0.089], [0.037, -0.089]]
laser_mount: {x: -0.032, y: 0.0, yaw: 0.0}
scanner:
  {beams: 360, fov_deg: 360.0, range_min: 0.12, range_max: 3.5, rate_hz: 5.0,
   # the stock driver (hls_lfcd_lds_driver, src/hlds_laser_publisher.cpp) publishes each raw
   # reading in mm / 1000, so "no return" arrives as 0.0, not +inf (docs/RESULTS.md,
   # "Scanner conventions"): 0.0 is unknown, not an obstacle at 0 m
   below_min_is_obstacle: false}
limits:
  max_linear_velocity: 0.22
  max_angular_velocity: 2.84
  max_linear_acceleration: 2.5
  max_linear_deceleration: 2.5
  max_angular_acceleration: 3.2
  max_angular_deceleration: 3.2
