# Simulator core defaults (SPEC.md: Task, Observation, Actions, Extrinsic reward),
# the paper's values. Load with SimConfig.from_yaml("config/sim.yaml").
robot:
  radius: 0.10          # m, disc
  forward_step: 0.06    # m per forward action
  turn_step_deg: 8.0    # degrees per turn action
laser:
  num_beams: 72
  fov_deg: 180.0        # beam i at -90 deg + i * 180/71 deg, right-most first
  max_range: 7.0        # m
reward:
  r_reach: 1.0
  r_collision: -5.0
  r_position: -0.05     # when the position did not change
  lambda_g: 0.15        # progress weight
  lambda_p: 1.0
  lambda_w: 0.0015915494309189533   # 1 / (200 pi), orientation penalty weight
task:
  goal_radius: 0.20     # m
  max_steps_train: 7000
  max_steps_eval: 400
  sample_margin: 0.02   # m of clearance beyond the radius for sampled poses
  min_start_goal_distance: 0.30
  max_sample_tries: 1000
