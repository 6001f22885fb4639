# ROBOTIS TurtleBot3 Waffle Pi. Sources:
# - velocities and size: ROBOTIS e-Manual, TurtleBot3 "Specifications" (max translational
#   velocity 0.26 m/s, max rotational velocity 1.82 rad/s; L x W x H 281 x 306 x 141 mm);
# - body and laser placement: turtlebot3_simulations, turtlebot3_gazebo/models/
#   turtlebot3_waffle_pi/model.sdf (base collision box 0.265 m centred at x = -0.064 m, wheels at
#   y = +-0.144 m, lidar_joint base_link -> base_scan at (-0.064, 0, 0.121), LDS 360 samples,
#   0.12-3.5 m, 5 Hz);
# - accelerations: turtlebot3_navigation2/param/waffle_pi.yaml, the DWB controller's limits
#   (acc_lim_x 3.0, decel_lim_x -2.5, acc_lim_theta 3.2, decel_lim_theta -3.2); 2.5 m/s^2 as
#   nav2's default for the linear acceleration.
footprint:
  # the spec's 281 x 306 mm around the base's centre at x = -0.064 m
  polygon: [[0.0765, 0.153], [-0.2045, 0.153], [-0.2045, -0.153], [0.0765, -0.153]]
laser_mount: {x: -0.064, y: 0.0, yaw: 0.0}
scanner:
  {beams: 360, fov_deg: 360.0, range_min: 0.12, range_max: 3.5, rate_hz: 5.0,
   # the stock driver (hls_lfcd_lds_driver, src/hlds_laser_publisher.cpp) publishes each raw
   # reading in mm / 1000, so "no return" arrives as 0.0, not +inf (docs/RESULTS.md,
   # "Scanner conventions"): 0.0 is unknown, not an obstacle at 0 m
   below_min_is_obstacle: false}
limits:
  max_linear_velocity: 0.26
  max_angular_velocity: 1.82
  max_linear_acceleration: 2.5
  max_linear_deceleration: 2.5
  max_angular_acceleration: 3.2
  max_angular_deceleration: 3.2
