# The paper's exact settings (config/train/icm_entropy.yaml, copied unchanged)
# plus the authors' input normalization: z-scores of every input with the
# statistics of the training map (SPEC.md: Observation), here
# config/normalization/map1_zscore.yaml (made by `curinav normalization
# measure`), instead of the project's map-independent scaling. For testing
# whether the policy still learns to spin in place under the paper's intrinsic
# reward clip (0.045) once the inputs are normalized as the authors did
# (docs/RESULTS.md, issue 8 item 3). The statistics travel inside every
# checkpoint this config trains, so evaluation needs no file.
variant: icm_entropy_paper_zscore
network:
  use_lstm: true
  input_normalization: zscore   # the authors' z-scores (default: scale)
  zscore_stats: map1            # config/normalization/map1_zscore.yaml
a3c:
  lr: 1.0e-4          # Adam, shared statistics
  betas: [0.9, 0.999]
  eps: 1.0e-8
  rollout_steps: 50   # K
  gamma: 0.99
  beta: 0.01          # entropy coefficient
  value_coef: 0.5     # total = policy + 0.5 * value
  grad_clip: 40.0     # actor-critic gradient norm
icm:
  enabled: true
  lambda_f: 0.2       # forward-loss weight
  intrinsic_clip: 0.045
  lambda_i: 1.0       # R = R_e + lambda_i * R_i
  lr: 1.0e-4
run:
  map: map1
  workers: 2          # the paper used 22 threads
  robots_per_worker: 1
  total_env_steps: 20000000
  seed: 1
  eval_interval_s: 60.0
  eval_episodes: 100
  checkpoint_interval_s: 300.0
  stop_at_success: 1.01   # > 1: never stop early
sim:
  robot: {radius: 0.10, forward_step: 0.06, turn_step_deg: 8.0}
  laser: {num_beams: 72, fov_deg: 180.0, max_range: 7.0}
  reward: {r_reach: 1.0, r_collision: -5.0, r_position: -0.05, lambda_g: 0.15, lambda_p: 1.0, lambda_w: 0.0015915494309189533}  # 1/(200 pi)
  task: {goal_radius: 0.20, max_steps_train: 7000, max_steps_eval: 400}
