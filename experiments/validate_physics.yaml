# Validation of the learned factors under realistic motion (`mrta validate-physics`):
# one cell (mu = 3, 3 poor of 6), theta learned on the kinematic model and, separately, on
# PyBullet; then physics evaluation runs of naive, known_state and policy_learner started
# from each learned policy. Sized for about 2 min on 2 quiet cores (README: 116 s; 231 s
# measured on a shared machine at load ~9).
name: validate_physics
seed: 0
backend: physics
tasks:
  per_robot: 20
learning:
  learning_auctions: 1000
experiment:
  mus: [3.0]
  n_poor: [3]
  strategies: [naive, policy_learner, known_state]
  runs: 4
