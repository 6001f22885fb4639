# ICM+Entropy with LSTM, trained for buildings it has never seen (issue 7): the
# learning settings of icm_entropy_fast.yaml on a stream of generated floor
# plans, with long goals, a goal-range curriculum and sensor and body
# randomization. The model this trained, the first generalist, shipped until
# generalist v2 (generalist_v2_icm_entropy.yaml) replaced it; it is kept at
# docs/results/generalization/generalist/generalist_icm_entropy.pt.
# generalist_entropy.yaml is the same run without the ICM (the paper's claim,
# tested on our maps).
#   run.maps: the three generator families (core/floorplan.py) in sizes from
#     rooms of 8 x 6 m to halls of 40 x 30 m, with clutter, half of the halls in
#     the SLAM-map look, plus map1 (the paper's training map). Generator seeds
#     below 900,000: 900,000-999,999 are the validation maps' (maps/validation/),
#     >= 1,000,000 the held-out suite's (maps/heldout/). Map2-map4 stay unseen.
#   run.map_switch_episodes 600: a worker's next map is ready long before
#     (prepared in a background thread, 0.03-1.3 s) and each map gets a few
#     hundred thousand env steps.
#   run.validation_maps: best.pt is picked on three generated maps of the
#     validation seeds (one per family, the hall 25 x 15 m) and map1.
#   sim.task goal_distance_max 15 m, geodesic (the paper: uniform over the free
#     region), with the curriculum widening it from 3 m by 1 m each time a
#     worker's training success over 400 episodes reaches 70 %;
#     step_cap_per_geodesic 2.5: an episode may take 2.5 x the geodesic in
#     forward steps (at least max_steps_train / max_steps_eval).
#   sim.observation.goal_encoding log: the goal distance stays informative
#     beyond the laser's 7 m (docs/SPEC_NOTES.md).
#   sim.randomization: a scanner of 3.5-12 m range with noise, dropped readings
#     and a yaw offset, a robot radius of 0.09-0.12 m and noise on the executed
#     step, drawn per episode (core/sensor.py; RandomizationConfig's defaults).
#   run.max_wall_s 7200: the issue's budget of about 2 hours on 2 cores.
variant: generalist_icm_entropy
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
  total_env_steps: 400000000
  seed: 1
  eval_interval_s: 60.0
  eval_episodes: 400
  eval_average_halflife_updates: 500.0
  checkpoint_interval_s: 120.0
  stop_at_success: 1.01
  max_wall_s: 7200.0
  maps:
    - map1
    - {family: rooms, width: [8, 30], height: [6, 20], seeds: [0, 899999], clutter: [0, 0.15]}
    - {family: rooms, width: [8, 30], height: [6, 20], seeds: [0, 899999], clutter: [0, 0.15], slam: true}
    - {family: hall, width: [15, 40], height: [10, 30], seeds: [0, 899999], clutter: [0, 0.2]}
    - {family: hall, width: [15, 40], height: [10, 30], seeds: [0, 899999], clutter: [0, 0.2], slam: true}
    - {family: angled, width: [8, 25], height: [8, 20], seeds: [0, 899999], clutter: [0, 0.15]}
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
    goal_distance_max: 15.0
    step_cap_per_geodesic: 2.5
  observation:
    goal_encoding: log
  randomization:
    enabled: true
