# The realistic experiment's teams (same seed, same physical profiles and calibration) in an
# empty arena with robot collisions off: the reference for the good robots' in-episode ratio
# actual / bid (summary.json factors measured_ratio) against the realistic world.
# naive only, no learning phase: `mrta run experiments/realistic_empty.yaml`.
name: realistic_empty
seed: 0
backend: physics
tasks:
  per_robot: 12
learning:
  learning_auctions: 0
profiles:
  mode: physical
  draw: [payload, weak_motor, wheel_radius, low_traction, battery]
  calibration: {legs: 24, bins: 3}   # ~500 s of driving, about one episode (battery)
experiment:
  mus: [1.0]
  n_poor: [3]
  strategies: [naive]
  runs: 4
