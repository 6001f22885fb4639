# The generalist v2 of generalist_v2_icm_entropy.yaml without the ICM (Entropy
# only): the same maps (with the dense family), goals to 30 m, scanner, memory
# (64 LSTM cells, the visit memory), curriculum, randomization, learning settings
# and budget (explained there); the only change is icm.enabled false. The pair
# tests the ICM against Entropy for the final design (issue 25, item 3).
variant: generalist_v2_entropy
network:
  use_lstm: true
  lstm_cells: 64
  laser_gain: 1.0
  feature_norm: true
a3c:
  lr: 1.0e-3
  betas: [0.9, 0.999]
  eps: 1.0e-8
  rollout_steps: 10
  gamma: 0.99
  gae_lambda: 0.95
  beta: 0.01
  value_coef: 0.5
  grad_clip: 40.0
icm:
  enabled: false
  lambda_f: 0.2
  intrinsic_clip: 0.02
  lambda_i: 1.0
  lr: 1.0e-3
run:
  map: map1
  workers: 2
  robots_per_worker: 64
  total_env_steps: 81585280
  seed: 1
  eval_interval_s: 60.0
  eval_episodes: 400
  eval_average_halflife_updates: 500.0
  checkpoint_interval_s: 120.0
  stop_at_success: 1.01
  max_wall_s: 0.0
  maps:
    - map1
    - {family: rooms, width: [8, 30], height: [6, 20], seeds: [0, 899999], clutter: [0, 0.15]}
    - {family: rooms, width: [8, 30], height: [6, 20], seeds: [0, 899999], clutter: [0, 0.15], slam: true}
    - {family: hall, width: [15, 40], height: [10, 30], seeds: [0, 899999], clutter: [0, 0.2]}
    - {family: hall, width: [15, 40], height: [10, 30], seeds: [0, 899999], clutter: [0, 0.2], slam: true}
    - {family: angled, width: [8, 25], height: [8, 20], seeds: [0, 899999], clutter: [0, 0.15]}
    - {family: dense, width: [5, 10], height: [4, 8], resolution: 0.01, seeds: [0, 899999], clutter: [0, 0.05]}
    - {family: dense, width: [5, 10], height: [4, 8], resolution: 0.02, seeds: [0, 899999], clutter: [0, 0.05]}
  map_switch_episodes: 600
  validation_maps: [validation/rooms, validation/hall, validation/angled, map1]
curriculum:
  enabled: true
  start_max: 3.0
  step: 1.0
  success: 0.7
  window_episodes: 400
sim:
  task:
    max_steps_train: 1000
    goal_distance_max: 30.0
    step_cap_per_geodesic: 2.5
  observation:
    goal_encoding: log
    visit_sectors: 8
  randomization:
    enabled: true
    scanner:
      num_readings: 185
      fov_deg: 184.0
      range_min: 0.12
