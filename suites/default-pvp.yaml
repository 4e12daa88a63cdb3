name: default-pvp
description: >-
  PVP as a reader of the README writes it, `{algo: pvp}` with every default (the shipped
  settings: PVP4Real's form, BC weight 20; training episodes ending at their first success),
  on reach-v3 with the bench's imperfect human, 10,000 env steps, on five seeds that no test
  uses (docs/algorithms.md, "Defaults that learn"). 5 runs, 6 min on 2 cores.
tasks: [reach-v3]
seeds: [100, 101, 102, 103, 104]
budget: {env_steps: 10000, eval_every: 2000}
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  pvp: {algo: pvp}
