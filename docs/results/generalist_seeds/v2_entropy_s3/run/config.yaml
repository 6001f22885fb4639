a3c:
  beta: 0.01
  betas:
  - 0.9
  - 0.999
  eps: 1.0e-08
  gae_lambda: 0.95
  gamma: 0.99
  grad_clip: 40.0
  lr: 0.001
  lr_anneal_env_steps: 0
  lr_drop_at_success: 0.0
  lr_drop_factor: 0.3
  lr_final_fraction: 0.1
  normalize_advantages: false
  rollout_steps: 10
  value_coef: 0.5
curriculum:
  enabled: true
  start_max: 3.0
  step: 1.0
  success: 0.7
  window_episodes: 400
icm:
  enabled: false
  intrinsic_clip: 0.02
  lambda_f: 0.2
  lambda_i: 1.0
  lr: 0.001
network:
  feature_norm: true
  init: torch
  input_normalization: scale
  laser_gain: 1.0
  lstm_cells: 64
  use_lstm: true
  zscore_stats: map1
run:
  checkpoint_interval_s: 120.0
  eval_average_halflife_updates: 500.0
  eval_episodes: 400
  eval_interval_env_steps: 0
  eval_interval_s: 60.0
  init_from: ''
  map: map1
  map_prefetch: true
  map_switch_episodes: 600
  maps:
  - map1
  - clutter:
    - 0.0
    - 0.15
    family: rooms
    height:
    - 6.0
    - 20.0
    resolution: 0.05
    seeds:
    - 0
    - 899999
    slam: false
    width:
    - 8.0
    - 30.0
  - clutter:
    - 0.0
    - 0.15
    family: rooms
    height:
    - 6.0
    - 20.0
    resolution: 0.05
    seeds:
    - 0
    - 899999
    slam: true
    width:
    - 8.0
    - 30.0
  - clutter:
    - 0.0
    - 0.2
    family: hall
    height:
    - 10.0
    - 30.0
    resolution: 0.05
    seeds:
    - 0
    - 899999
    slam: false
    width:
    - 15.0
    - 40.0
  - clutter:
    - 0.0
    - 0.2
    family: hall
    height:
    - 10.0
    - 30.0
    resolution: 0.05
    seeds:
    - 0
    - 899999
    slam: true
    width:
    - 15.0
    - 40.0
  - clutter:
    - 0.0
    - 0.15
    family: angled
    height:
    - 8.0
    - 20.0
    resolution: 0.05
    seeds:
    - 0
    - 899999
    slam: false
    width:
    - 8.0
    - 25.0
  - clutter:
    - 0.0
    - 0.05
    family: dense
    height:
    - 4.0
    - 8.0
    resolution: 0.01
    seeds:
    - 0
    - 899999
    slam: false
    width:
    - 5.0
    - 10.0
  - clutter:
    - 0.0
    - 0.05
    family: dense
    height:
    - 4.0
    - 8.0
    resolution: 0.02
    seeds:
    - 0
    - 899999
    slam: false
    width:
    - 5.0
    - 10.0
  max_wall_s: 0.0
  robots_per_worker: 64
  seed: 3
  stop_at_success: 1.01
  tensorboard: false
  total_env_steps: 81585280
  validation_maps:
  - validation/rooms
  - validation/hall
  - validation/angled
  - map1
  workers: 2
sim:
  laser:
    fov_deg: 180.0
    max_range: 7.0
    num_beams: 72
  observation:
    goal_distance_scale: 1.0
    goal_encoding: log
    visit_capacity: 512
    visit_radius_m: 2.0
    visit_saturation: 4.0
    visit_sectors: 8
    visit_spacing_m: 0.25
  randomization:
    angle_offset_deg:
    - -2.0
    - 2.0
    drop_rate:
    - 0.0
    - 0.05
    enabled: true
    forward_noise:
    - 0.0
    - 0.1
    laser_max_range:
    - 3.5
    - 12.0
    range_noise:
    - 0.0
    - 0.015
    range_noise_rel:
    - 0.0
    - 0.02
    robot_radius:
    - 0.09
    - 0.12
    scanner:
      below_min_is_obstacle: true
      dropout: nan
      fov_deg: 184.0
      max_hold_scans: 5
      no_return: inf
      num_readings: 185
      range_min: 0.12
    turn_noise:
    - 0.0
    - 0.1
  reward:
    lambda_g: 0.15
    lambda_p: 1.0
    lambda_w: 0.0015915494309189533
    r_collision: -5.0
    r_position: -0.05
    r_reach: 1.0
  robot:
    forward_step: 0.06
    radius: 0.1
    turn_step_deg: 8.0
  task:
    goal_distance_max: 30.0
    goal_distance_min: 0.0
    goal_radius: 0.2
    goal_sources: 16
    max_sample_tries: 1000
    max_steps_eval: 400
    max_steps_train: 1000
    min_start_goal_distance: 0.3
    sample_margin: 0.02
    step_cap_per_geodesic: 2.5
variant: generalist_v2_entropy
