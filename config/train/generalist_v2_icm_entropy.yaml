# Generalist v2 (issue 25, items 1 and 3): the memory candidate chosen in the
# ablation, generalist_lstm64_visits_icm_entropy.yaml (64 LSTM cells and the
# visit memory; through it generalist_icm_entropy.yaml, whose header explains
# every setting kept here), with a training stream that contains what it fails
# on. generalist_v2_entropy.yaml is the same run without the ICM.
# Changes against generalist_lstm64_visits_icm_entropy.yaml, and nothing else:
#   variant: generalist_v2_icm_entropy.
#   run.maps: two specs of the dense family (core/floorplan.py, DenseConfig):
#     buildings of 5-10 x 4-8 m with 0.05 m walls, doors of 0.45-0.8 m,
#     closets and chains of inner rooms up to 4 doors deep, one spec at 0.01 m
#     per cell (map3/map4's) and one at 0.02 m, each with light clutter. With 8
#     entries the stream draws a dense building for 2 of 8 maps (the old
#     entries keep 1/8 each). Seeds below 900,000 as every spec (900,000-999,999
#     validation, >= 1,000,000 held-out); map3/map4 stay unseen: they are
#     5.33 x 3.76 m, and no dense map has a side below 4 m.
#   run.validation_maps: unchanged (the old families and map1), so best.pt is
#     picked on the same maps as the earlier generalists'.
#   sim.task.goal_distance_max 30 m (was 15): the curriculum's upper end (the
#     worker's goal range widens from curriculum.start_max by curriculum.step up
#     to goal_distance_max); on a map whose longest geodesic is shorter, goals
#     are drawn over all its distances. The step cap follows the geodesic
#     (step_cap_per_geodesic 2.5: 1250 forward steps at 30 m).
#   sim.randomization.scanner: 185 readings at 1 deg over 184 deg, range_min
#     0.12 m: the readings a 1-deg 360-deg scanner (the TurtleBot3's LDS-01) has
#     within the model's 180 deg and half a beam beyond, min-pooled to the 72
#     beams by the scan adapter as policy_node does. Before, training cast the 72
#     beams directly, and the pooled geometry alone cost the 64-cell models
#     2.6-3.3 points on map4 (tools/lds01_ablation.py).
#     Casting and pooling 185 rays costs about 1.5x the randomized simulator's
#     CPU time per step (curinav bench sim prints it).
#   The budget in the file: 81,585,280 env steps (the seeds' budget of the
#     memory ablation and the ICM/Entropy runs), no wall-clock limit.
variant: generalist_v2_icm_entropy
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
  enabled: true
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
