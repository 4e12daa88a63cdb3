name: imitation-refits
description: >-
  HG-DAgger's and Sirius's incremental refits (2 gradient steps per human row added since the
  last fit, the default since 2026-12-17) against their refits before (1,000 steps at every
  refit, every 500 env steps), in the bench's setting: its three tasks, five seeds, human and
  budget. Decides whether the incremental form learns worse. 60 runs, about 40 min on 2 cores.
extends: base/meta-world.yaml
budget:
  # as the bench's
  eval_until_success: true
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  hg_dagger: {algo: hg_dagger, initial_demo_steps: 500}
  hg_dagger_full_refits: {algo: hg_dagger, initial_demo_steps: 500, updates_per_new_row: null}
  sirius: {algo: sirius, initial_demo_steps: 500}
  sirius_full_refits: {algo: sirius, initial_demo_steps: 500, updates_per_new_row: null}
decide:
  comparisons:
    - {algorithm: hg_dagger, vs: hg_dagger_full_refits}
    - {algorithm: sirius, vs: sirius_full_refits}
