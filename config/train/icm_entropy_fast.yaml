# ICM+Entropy with LSTM, set up to solve map1 fast on 2 CPU cores; the default
# of `curinav train` and the shared settings of `curinav reproduce`.
# Differences from the paper's values (config/train/icm_entropy.yaml) and why;
# the runs behind each choice are in docs/RESULTS.md:
#   run.robots_per_worker 64 (paper: 1 robot per worker, 22 workers): a worker's
#     time goes mostly into per-call torch overhead (`curinav bench train
#     --breakdown`), so batching robots is nearly free: 64 robots give ~1.3x the
#     env steps/s of 32 and ~4x those of 8; losses are averaged over the B
#     robots, so B = 1 is exactly the paper's update.
#   a3c.rollout_steps 10 (paper 50): with 64 robots a rollout already holds 640
#     transitions; shorter rollouts give more updates per env step.
#   a3c.gae_lambda 0.95 (paper 1.0, plain n-step returns): lower-variance
#     advantages; with B = 16-32 it learned as fast per env step as B = 8
#     without it, where B = 32 without it was slower.
#   a3c.lr / icm.lr 1.0e-3 (paper 1e-4): with 2 workers there are far fewer
#     updates per hour than with 22, so each update takes a larger step
#     (2e-3 with B = 64 stalled at 22 %).
#   icm.intrinsic_clip 0.02 (paper 0.045): with our map-independent observation
#     scaling the forward error sits near the 0.045 cap, which all but cancels the
#     -0.05 turn-in-place penalty and makes spinning forever the best policy
#     (0 % success after 2.4 M env steps with the paper's clip).
#   sim.task.max_steps_train 1000 (paper 7000): early in training a robot that
#     wanders keeps its episode for up to 7000 steps (episodes averaged ~700
#     steps over the first 5 M env steps); a 1000-step cap (2.5x the evaluation
#     cap; a truncation, so the value is bootstrapped) gives more fresh
#     start/goal pairs per env step.
#   run.eval_average_halflife_updates 500 (paper: the live weights): the
#     evaluator scores, and best.pt keeps, a moving average of the weights
#     (weight_average.py), which swings far less between evaluations than the
#     live weights do at lr 1e-3.
#   network.feature_norm true (paper: no normalization layer): a LayerNorm on the
#     trunk's 16 features before the LSTM. Without it some seeds stalled at 0-20 %
#     validation for 14 M env steps: the LSTM's gates had saturated (its output
#     varied by 1e-7 over 512 map1 states), so policy and value ignored the laser
#     and got no gradient; with it the same seed passed 90 % at 11 M env steps.
#   run.eval_episodes 400 every 20 s: a finer and less noisy validation curve for
#     picking best.pt (100 episodes once let a 97 % validation pick a model that
#     scored 90 % on the test set; with 200, a 99.0 % validation picked one that
#     scored 97.3 %).
variant: icm_entropy_fast
network:
  use_lstm: true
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
  enabled: true
  lambda_f: 0.2
  intrinsic_clip: 0.02
  lambda_i: 1.0
  lr: 1.0e-3
run:
  map: map1
  workers: 2
  robots_per_worker: 64
  total_env_steps: 200000000
  seed: 1
  eval_interval_s: 20.0
  eval_episodes: 400
  eval_average_halflife_updates: 500.0
  checkpoint_interval_s: 120.0
  stop_at_success: 1.01
  max_wall_s: 1200.0
sim:
  task:
    max_steps_train: 1000
