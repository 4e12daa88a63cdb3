name: task-pilot
description: >-
  The pilot that chose the bench's second task (docs/suites.md, "Choosing the bench's tasks"):
  the methods of the bench and of ratio-schedules, Sirius and the expert on the MT10 tasks
  that the bench did not already hold and whose scripted expert solves at least 0.9 of the
  fixed evaluation goals, one seed that the bench does not use, the bench's human and budget
  (evaluation for the full horizon). 48 runs, about 40 min on 2 cores.
extends: base/meta-world.yaml
seeds: [100]
tasks: [push-v3, door-open-v3, drawer-open-v3, drawer-close-v3, window-open-v3, window-close-v3]
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  pvp: {algo: pvp}
  pvp_2to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
  pvp_sched: {algo: pvp_reweight, ratio: {mode: scheduled, start: 4.0, end: 1.0, shape: cosine}}
  pvp_adapt: {algo: pvp_reweight, ratio: {mode: adaptive, rule: intervention_rate, min: 1.0, max: 4.0}}
  bc: {algo: bc, demo_steps: 2000}
  hg_dagger: {algo: hg_dagger, initial_demo_steps: 500}
  sirius: {algo: sirius, initial_demo_steps: 500}
  expert: {algo: expert}
