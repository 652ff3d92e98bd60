# The realistic experiment (issue 9): 6 robots whose poor performers are physically degraded
# (payload, weak motor, wrong wheel radius, low traction, draining battery; profiles drawn per
# cell, see README "Physical robot profiles"), 2/3/4 degraded robots, the four strategies, on
# PyBullet. Every robot's true factor is its calibrated ratio (`mrta calibrate`); mu is unused.
# Run it with `mrta validate-physics experiments/realistic.yaml`: the Fig. 5 strategies plus
# policy_learner started from theta learned on the kinematic model (calibrated scalars).
name: realistic
seed: 0
backend: physics
tasks:
  per_robot: 20
learning:
  learning_auctions: 1000
profiles:
  mode: physical
  draw: [payload, weak_motor, wheel_radius, low_traction, battery]
experiment:
  mus: [1.0]
  n_poor: [2, 3, 4]
  strategies: [no_cooperation, naive, policy_learner, known_state]
  runs: 10
