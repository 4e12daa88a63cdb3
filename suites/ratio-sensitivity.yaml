name: ratio-sensitivity
description: >-
  The source paper's ratio sweep: PVP-reweight at human:agent 1:1 (that is pvp), 2:1, 3:1
  and 4:1 on two of the bench tasks, two seeds, the bench's imperfect human and budget; its
  report adds the success-per-ratio plot. Measured wall time: 12 min (720 s) on 2 cores,
  2026-12-14.
extends: base/meta-world.yaml
seeds: 2
tasks: [reach-v3, button-press-topdown-v3]
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  # The shipped PVP settings (base/pvp.yaml); only the ratio varies.
  ratio_1to1: {algo: pvp}
  ratio_2to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
  ratio_3to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 3.0}}
  ratio_4to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 4.0}}
