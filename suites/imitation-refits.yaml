name: imitation-refits
description: >-
  HG-DAgger's and Sirius's incremental refits (hg_dagger: 2 gradient steps per human row added
  since the last fit, its default since 2026-12-17; sirius: 0.5 per new row) against their
  refits before (1,000 steps at every refit, every 500 env steps; Sirius's default), in the
  bench's setting: its three tasks, five seeds, human and budget. Decides whether the
  incremental form learns worse (hg_dagger: not worse, +0.10 unresolved; sirius: worse). 60
  runs, about 90 min on 2 cores (the full refits cost 2x to 3x the incremental ones).
extends: base/meta-world.yaml
budget:
  # as the bench's
  eval_until_success: true
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  hg_dagger: {algo: hg_dagger, initial_demo_steps: 500}
  hg_dagger_full_refits: {algo: hg_dagger, initial_demo_steps: 500, updates_per_new_row: null}
  sirius: {algo: sirius, initial_demo_steps: 500, updates_per_new_row: 0.5}
  sirius_full_refits: {algo: sirius, initial_demo_steps: 500, updates_per_new_row: null}
decide:
  delta: 0.1  # the smallest difference in success that matters
  comparisons:
    - {algorithm: hg_dagger, vs: hg_dagger_full_refits}
    - {algorithm: sirius, vs: sirius_full_refits}
