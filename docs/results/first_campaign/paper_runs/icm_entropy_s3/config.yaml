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
  rollout_steps: 10
  value_coef: 0.5
icm:
  enabled: true
  intrinsic_clip: 0.02
  lambda_f: 0.2
  lambda_i: 1.0
  lr: 0.001
network:
  laser_gain: 1.0
  use_lstm: true
run:
  checkpoint_interval_s: 120.0
  eval_episodes: 200
  eval_interval_s: 30.0
  map: map1
  max_wall_s: 0.0
  robots_per_worker: 32
  seed: 3
  stop_at_success: 1.01
  total_env_steps: 18000000
  workers: 2
sim:
  laser:
    fov_deg: 180.0
    max_range: 7.0
    num_beams: 72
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
    goal_radius: 0.2
    max_sample_tries: 1000
    max_steps_eval: 400
    max_steps_train: 7000
    min_start_goal_distance: 0.3
    sample_margin: 0.02
variant: icm_entropy
