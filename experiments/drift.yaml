# Drift: robots whose cost factor changes while they work (kinematic). One long episode per
# run (200 tasks per auctioneer, 6000 s); robot 0 steps from 1 to 3 at 3000 s; robot 1
# ramps from 1 to 2.5 over [1500, 4500] s; robot 2 degrades to 2 at 1000 s and recovers
# at 4000 s. Every learner learns online from theta = 1, with and without the CUSUM change
# detector (`mrta drift experiments/drift.yaml`).
name: drift
seed: 0
backend: kinematic
team:
  degradation:
    - {robot: 0, kind: step, start: 3000.0, to: 3.0}
    - {robot: 1, kind: ramp, start: 1500.0, end: 4500.0, to: 2.5}
    - {robot: 2, kind: step, start: 1000.0, to: 2.0}
    - {robot: 2, kind: recovery, start: 4000.0}
tasks:
  per_robot: 200
experiment:
  mus: [2.0]
  n_poor: [0]
  runs: 10
