name: paper-replication
description: >-
  The source paper's experiment on Meta-World: PVP-TD3 against PVP_reweight-TD3 at 2:1, and
  the ratio sweep 1:1 (pvp), 2:1, 3:1, 4:1, every run trained on one shared dataset of human
  interventions per task (collected once by PVP-TD3 with the bench's slightly imperfect
  simulated human, epsilon 0.05 and kappa 0.1); the agents then gather their own data online
  without further human help. Three tasks, five seeds, 10,000 env steps per run. Measured
  wall time: 108 min on 2 cores with tests beside it, the datasets included, 2026-12-17.
extends: base/meta-world.yaml
seeds: 5
tasks: [reach-v3, button-press-topdown-v3, pick-place-v3]
decide: {vs: pvp, delta: 0.1}  # every ratio against 1:1; 0.1: the smallest difference that matters
datasets:
  # One dataset per task, the same for every algorithm and seed: the paper's protocol, on data
  # that no longer differs between runs. Collected by `benchsuite run` when missing.
  pvp-imperfect-v0:
    algorithm: {algo: pvp}
    human: {model: simulated, epsilon: 0.05, kappa: 0.1}
    seed: 0
humans:
  recorded: {model: dataset, dataset: pvp-imperfect-v0}
algorithms:
  # The shipped PVP settings (base/pvp.yaml).
  pvp: {algo: pvp}
  pvp_2to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
  pvp_3to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 3.0}}
  pvp_4to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 4.0}}
