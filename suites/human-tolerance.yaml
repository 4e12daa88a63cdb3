name: human-tolerance
description: >-
  Does the bench's ranking depend on how tolerant the human is? If a strict driver is what
  sinks PVP on MetaDrive, a strict human may sink it on Meta-World too. The bench's methods,
  tasks, seeds and budget under three settings of the intention rule `direction`: the
  default (a motion more than 37 degrees and 0.3 off the expert's violates: cosine 0.8), a looser
  one (60 degrees: cosine 0.5) and a loose one (90 degrees: cosine 0). The human errs and
  misses as the bench's does. Verdicts per setting: the best PVP variant against the best
  imitation learner. 180 runs; the 60 with the default rule are the bench's own (copy
  baselines/bench in to reuse them), the 120 others about 110 min on 2 cores.
extends: base/pvp.yaml
budget:
  eval_until_success: true
humans:
  # the default rule (cosine 0.8), written as the bench writes it: these are the bench's runs
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
  cos0.5: {model: simulated, epsilon: 0.05, kappa: 0.1, rule: direction, threshold: 0.5}
  cos0: {model: simulated, epsilon: 0.05, kappa: 0.1, rule: direction, threshold: 0.0}
algorithms:
  bc: {algo: bc, demo_steps: 2000}
  hg_dagger: {algo: hg_dagger, initial_demo_steps: 500}
decide:
  delta: 0.1
  comparisons:
    - name: best PVP vs best imitation
      algorithm: [pvp, pvp_2to1]
      vs: [bc, hg_dagger]
