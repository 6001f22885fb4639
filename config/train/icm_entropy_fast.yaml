# ICM+Entropy with LSTM, set up to train on map1 in one hour on 2 CPU cores.
# Differences from the paper's values (config/train/icm_entropy.yaml) and why;
# the runs behind each choice are in docs/RESULTS.md:
#   run.robots_per_worker 8 (paper: 1 robot per worker, 22 workers): batched
#     workers give several times the env steps/s of B = 1 workers on 2 cores;
#     losses are averaged over the B robots, so B = 1 is exactly the paper's update.
#   a3c.rollout_steps 20 (paper 50): with B = 8 robots a rollout already holds
#     160 transitions; shorter rollouts give more updates per env step.
#   a3c.lr / icm.lr 1.0e-3 (paper 1e-4): with 2 workers there are far fewer
#     updates per hour than with 22, so each update takes a larger step.
#   icm.intrinsic_clip 0.02 (paper 0.045): with our map-independent observation
#     scaling the forward error sits near the 0.045 cap, which all but cancels the
#     -0.05 turn-in-place penalty and makes spinning forever the best policy
#     (0 % success after 2.4 M env steps with the paper's clip).
variant: icm_entropy_fast
network:
  use_lstm: true
  laser_gain: 1.0
a3c:
  lr: 1.0e-3
  betas: [0.9, 0.999]
  eps: 1.0e-8
  rollout_steps: 20
  gamma: 0.99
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
  robots_per_worker: 8
  total_env_steps: 200000000
  seed: 1
  eval_interval_s: 60.0
  eval_episodes: 100
  checkpoint_interval_s: 120.0
  stop_at_success: 1.01
  max_wall_s: 3600.0
