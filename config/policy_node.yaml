# policy_node parameters (the defaults). Use with:
#   ros2 run curinav_ros policy_node --ros-args --params-file config/policy_node.yaml
# On a real robot name its profile (robot: "turtlebot3_burger"): rate_hz 0 then derives the rate
# that keeps the trained steps within the base's limits (3.67 Hz: 0.22 m/s on a Burger).
policy_node:
  ros__parameters:
    # policy checkpoint (.pt); empty = the bundled generalist policy
    model: ""
    # LaserScan input (any beam count and field of view)
    scan_topic: "scan"
    # Odometry input (pose in odom_frame)
    odom_topic: "odom"
    # goal input, PoseStamped in odom_frame or a frame TF links to it
    goal_topic: "goal_pose"
    # velocity command output
    cmd_topic: "cmd_vel"
    # publish geometry_msgs/TwistStamped instead of Twist
    stamped: false
    # robot profile (config/robots: turtlebot3_burger, turtlebot3_waffle_pi, generic; or a YAML
    # path): its velocity limits bound rate_hz; empty = none
    robot: ""
    # commands per second; sets the velocities (one step per period); 0 = the robot profile's
    # highest rate within its limits, or 10 without a profile ([0, 1000])
    rate_hz: 0.0
    # with a robot profile and the timer trigger: cmd_vel goes out at this rate, ramped toward each
    # decision's velocity within the profile's acceleration limits; 0 = one command per decision
    # ([0, 1000])
    control_rate_hz: 20.0
    # with a robot profile: the safety shield slows forward commands near readings ahead and cuts
    # those it could not stop in time, and turns that would sweep the body into a reading; false
    # turns it off (a warning at start)
    safety: true
    # timer: act at rate_hz; scan: act once per new scan (lockstep sim) (timer | scan)
    trigger: "timer"
    # stop when this close (m) to the goal ([0, 100])
    goal_tolerance: 0.2
    # a scan or odometry older than this (s) gives a zero Twist ([0.001, 3600])
    scan_timeout: 0.5
    # frame of odometry; goals in other frames are moved into it by TF
    odom_frame: "odom"
    # longest wait (s) for the TF of a goal in another frame ([0, 10])
    tf_timeout: 0.1
    # a goal in another frame is re-transformed at every decision; without a transform for longer
    # than this (s), zero commands until TF is back ([0, 3600])
    tf_stale_timeout: 1.0
    # the robot's base frame: TwistStamped commands' frame id; laser_mount's
    base_frame: "base_link"
    # the laser's pose in base_frame, its scans re-projected to the centre: "" = the robot
    # profile's (the centre without one); "x, y, yaw" (m, m, rad) = this one; "tf" = TF's
    # base_frame -> the scan's frame_id, looked up at the first scan (needs tf2_ros)
    laser_mount: ""
    # a reading below range_min is an obstacle at 0 m (REP 117); false: unknown (drivers reporting 0);
    # not given: the robot profile's scanner.below_min_is_obstacle. A value in this file counts as
    # given: with a robot profile, delete the line to take the profile's (false on a TurtleBot3).
    below_min_is_obstacle: true
    # a reading at range_max is 'no return' (nothing in range), as +inf (REP 117 names reporting no
    # return as exactly range_max the common practice); false: a hit at range_max
    range_max_is_no_return: true
    # scans an invalid (NaN) beam keeps its last valid value before neighbours fill it ([0, 1000])
    max_hold_scans: 5
    # name of the NavigateToPose action server (with nav2_msgs)
    action_name: "navigate_to_pose"
    # action feedback per second ([0.1, 100])
    feedback_rate_hz: 5.0
    # time budget (s) of an action goal; 0 = scaled with the distance: goal_timeout_min +
    # goal_timeout_factor x the straight-line time at full forward speed ([0, 1000000])
    goal_timeout: 0.0
    # the scaled budget's fixed part (s) ([0, 1000000])
    goal_timeout_min: 20.0
    # the scaled budget: this many times the straight-line time ([0, 10000])
    goal_timeout_factor: 4.0
    # an action goal farther than this (m, straight line from the robot) is refused; 0 = no limit ([0,
    # 1000000])
    max_goal_distance: 30.0
    # an action goal is aborted once the scan or odometry, or the goal's transform, has been stale
    # this long (s) ([0, 3600])
    action_stale_timeout: 5.0
    # publish /diagnostics (diagnostic_msgs/DiagnosticArray) once a second
    diagnostics: true
    # /diagnostics: WARN when fewer scans per second came ([0, 1000])
    diag_scan_rate_warn: 3.0
    # /diagnostics: WARN when the scan or odometry is older (s) ([0, 3600])
    diag_age_warn: 0.25
    # /diagnostics: WARN when a decision took longer (s) ([0, 3600])
    diag_latency_warn: 0.05
    # /diagnostics: ERROR when a decision took longer (s) ([0, 3600])
    diag_latency_error: 0.25
    # run as a managed (lifecycle) node: configure loads the model and parameters, activate starts
    # commanding, deactivate sends one zero command and stops
    lifecycle: false
