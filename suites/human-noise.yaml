name: human-noise
description: >-
  How the ranking changes as the human gets worse: an epsilon (own error rate) x kappa (miss
  rate) grid of simulated humans, 3 x 3, over PVP-TD3 (the shipped settings), HG-DAgger and
  BC on button-press-topdown (where success saturates) and pick-place (where it parts), two
  seeds, 5,000 env steps; eq. 7's bound is checked in every run (the leaderboard's "eq.7
  held" column) and the report draws success and S against epsilon and kappa. Measured
  wall time: 43 min on 2 cores (button-press 16 min, pick-place 27), 2026-12-14.
extends: base/meta-world.yaml
seeds: 2
budget:
  env_steps: 5000
  eval_every: 1000
tasks: [button-press-topdown-v3, pick-place-v3]
humans:
  eps0_kappa0: {model: simulated, epsilon: 0.0, kappa: 0.0}
  eps0_kappa0.2: {model: simulated, epsilon: 0.0, kappa: 0.2}
  eps0_kappa0.4: {model: simulated, epsilon: 0.0, kappa: 0.4}
  eps0.1_kappa0: {model: simulated, epsilon: 0.1, kappa: 0.0}
  eps0.1_kappa0.2: {model: simulated, epsilon: 0.1, kappa: 0.2}
  eps0.1_kappa0.4: {model: simulated, epsilon: 0.1, kappa: 0.4}
  eps0.2_kappa0: {model: simulated, epsilon: 0.2, kappa: 0.0}
  eps0.2_kappa0.2: {model: simulated, epsilon: 0.2, kappa: 0.2}
  eps0.2_kappa0.4: {model: simulated, epsilon: 0.2, kappa: 0.4}
algorithms:
  pvp: {algo: pvp}
  hg_dagger: {algo: hg_dagger, initial_demo_steps: 500}
  bc: {algo: bc, demo_steps: 1000}
