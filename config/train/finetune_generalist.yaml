# Fine-tuning the shipped generalist on one floor plan (a robot's own building):
#   curinav train --config finetune_generalist --map MY_MAP.yaml --out runs/my_floor_ft
# The generalist's settings (generalist_v2_icm_entropy.yaml: network with 64 LSTM
# cells and the 8-sector visit memory, ICM, randomization with the pooled 1-deg
# scanner, goals by geodesic distance up to 30 m, the step caps), with these changes:
#   run.init_from generalist_icm_entropy: the run starts from the bundled generalist's
#     weights (its ICM, not shipped, starts from network.init); optimizer and counters
#     start afresh.
#   run.maps [] and run.validation_maps []: training and validation on run.map alone
#     (--map), best.pt picked on it (run.eval_episodes 100 of its fixed validation set).
#   a3c.lr 3e-4 (the generalist's 1e-3 / 3.3): small steps away from weights that
#     already drive well, the usual fine-tuning choice.
#   curriculum off: the whole goal range from the start (the policy is trained).
#   run.max_wall_s 900: 15 minutes; --steps or a longer max_wall_s for more.
variant: finetune_generalist
network:
  use_lstm: true
  lstm_cells: 64
  laser_gain: 1.0
  feature_norm: true
a3c:
  lr: 3.0e-4
  betas: [0.9, 0.999]
  eps: 1.0e-8
  rollout_steps: 10
  gamma: 0.99
  gae_lambda: 0.95
  beta: 0.01
  value_coef: 0.5
  grad_clip: 40.0
icm:
  enabled: true
  lambda_f: 0.2
  intrinsic_clip: 0.02
  lambda_i: 1.0
  lr: 1.0e-3
run:
  map: map1
  workers: 2
  robots_per_worker: 64
  total_env_steps: 400000000
  seed: 1
  eval_interval_s: 60.0
  eval_episodes: 100
  eval_average_halflife_updates: 500.0
  checkpoint_interval_s: 120.0
  stop_at_success: 1.01
  max_wall_s: 900.0
  init_from: generalist_icm_entropy
  maps: []
  map_switch_episodes: 600
  validation_maps: []
curriculum:
  enabled: false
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
