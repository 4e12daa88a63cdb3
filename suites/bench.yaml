name: bench
description: >-
  What `make bench` runs: the PVP family's two published variants (PVP-TD3 and PVP_reweight
  at the paper's 2:1) against behaviour cloning and HG-DAgger, on three Meta-World tasks of
  rising difficulty, five seeds, one slightly imperfect simulated human (epsilon 0.05, kappa
  0.1), 10,000 env steps per run; it decides 2:1 against 1:1 and the best PVP variant
  against the best imitation learner.
extends: base/pvp.yaml
budget:
  # success is what it ranks: evaluation episodes end at their first success (the same
  # success; the return is that up to it, where the paper plays the full horizon)
  eval_until_success: true
  # the final evaluation, the one verdicts read, plays 50 goals, the curve's other points 10:
  # the least CPU per unit of precision (docs/suites.md, "The final evaluation's size")
  final_eval_episodes: 50
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  # pvp and pvp_2to1 come from base/pvp.yaml: the shipped PVP settings, chosen by
  # suites/pvp-forms.yaml (docs/algorithms.md). The scheduled and adaptive ratios are in
  # ratio-schedules.yaml; the scripted expert (1.00 on every run here: the ceiling) and the
  # reward-only TD3 in references.yaml. Sirius (about 100 s a run, with its full refits)
  # would take the bench past an hour on 2 cores; add it with
  # --set 'algorithms.sirius={algo: sirius, initial_demo_steps: 500}'.
  bc: {algo: bc, demo_steps: 2000}
  hg_dagger: {algo: hg_dagger, initial_demo_steps: 500}
decide:
  delta: 0.1  # the smallest difference in success that matters
  comparisons:
    - {algorithm: pvp_2to1, vs: pvp}
    - name: best PVP vs best imitation
      algorithm: [pvp, pvp_2to1]
      vs: [bc, hg_dagger]
