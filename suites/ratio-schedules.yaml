name: ratio-schedules
description: >-
  The PVP family whole on the bench's tasks, seeds, human and budget: PVP-TD3 (1:1), the fixed
  2:1 of PVP_reweight, a cosine schedule from 4:1 to 1:1 and the adaptive ratio (the
  intervention-rate rule in [1, 4]), each against PVP-TD3. The bench keeps the two published
  forms only, to afford five seeds in an hour; this suite takes about 50 min on 2 cores
  (estimated from the bench's per-run times, not yet run in full).
extends: base/pvp.yaml
budget:
  # as the bench's
  eval_until_success: true
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  # pvp and pvp_2to1 from base/pvp.yaml; the schedules in the same settings
  pvp_sched: {algo: pvp_reweight, ratio: {mode: scheduled, start: 4.0, end: 1.0, shape: cosine}}
  pvp_adapt: {algo: pvp_reweight, ratio: {mode: adaptive, rule: intervention_rate, min: 1.0, max: 4.0}}
decide: {vs: pvp, delta: 0.1}
