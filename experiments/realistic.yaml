# The realistic experiment (issue 9), sized for a shared 2-core machine (12 tasks per robot,
# 480 learning auctions, 10 runs): 6 robots in a 50 m arena with generated obstacles
# (5 % of the area), robot-robot collisions on with ORCA avoidance; the poor performers are
# physically degraded (payload, weak motor, wrong wheel radius, low traction, draining
# battery; profiles drawn per cell, see README "Physical robot profiles"), 2/3/4 degraded
# robots, the four strategies, on PyBullet. Every robot's true factor is its calibrated ratio
# (`mrta calibrate`, empty arena); mu is unused. `mrta validate-physics` runs the Fig. 5
# strategies plus policy_learner started from theta learned on the kinematic model
# (calibrated scalars, same obstacles and planner).
name: realistic
seed: 0
backend: physics
arena:
  obstacles:
    density: 0.05
  surfaces:          # zones of carpet, gravel and grass (~10 % of the floor) unknown to the bids
    density: 0.1
  layouts: held_out  # learning and every evaluation run in a layout of its own (validated where not learned)
robot:
  localization: odometry_fix   # wheel odometry + an absolute fix every 5 s (docs/navigation.md)
  odometry: {encoder_noise: 0.01, fix_period: 5.0, fix_noise: 0.05, fix_heading_noise: 0.02}
physics:
  robot_collisions: true
  avoidance: orca
tasks:
  per_robot: 12
learning:
  learning_auctions: 480
profiles:
  mode: physical
  draw: [payload, weak_motor, wheel_radius, low_traction, battery, tyre, aged_battery, hot_motor]
  initial_soc: [0.6, 1.0]   # battery robots do not always start full
  calibration: {legs: 24, bins: 3, solve_legs: 8}   # ~500 s of driving, about one episode (battery)
  # severity chosen by calibration: each poor robot's target ratio is uniform in [1.5, 3.5]
  # (the paper's poor performers take 2-3x), its profile drawn from `draw` among those that
  # reach it, its value solved in physics. Chosen before any Fig. 5 run; not to be changed
  # after looking at results (docs/results/calibration.md "Severity targets").
  target_ratio: [1.5, 3.5]
experiment:
  # The validation (`mrta validate-physics`, docs/results/validation.md), sized before any run
  # for about 1 h on 2 cores: one cell, 4 of 6 robots degraded (the cell whose seeded team has
  # the most physical causes), 30 runs (paired CI half-width ~1e-3 of the score from the
  # spread of the earlier 10-run realistic study), learners pgrl and running_mean, each with
  # the scalar and the phase cost model, learned on the kinematic backend (calibrated models)
  # and on physics; the earlier 3-cell failure study ran at commit 0d7e54c.
  mus: [1.0]
  n_poor: [4]
  strategies: [no_cooperation, naive, policy_learner, known_state]
  learners: [pgrl, running_mean]
  models: [scalar, phases]
  runs: 30
