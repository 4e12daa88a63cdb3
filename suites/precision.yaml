name: precision
description: >-
  Does PVP's bfloat16 update change the bench's figures? The bench (its tasks, seeds, budget
  and human) with pvp and pvp_2to1 once more under `precision: bfloat16`: the update's matrix
  products in bfloat16, the weights, Adam and the losses in float32 (docs/algorithms.md,
  "Speed"). Each bfloat16 label against its float32 one, paired by seed. 90 runs; the 60 of
  the bench are its own (copy baselines/bench in to reuse them), the 30 others about 30 min
  on 2 cores.
extends: bench.yaml
algorithms:
  pvp_bfloat16: {algo: pvp, precision: bfloat16}
  pvp_2to1_bfloat16:
    algo: pvp_reweight
    ratio: {mode: fixed, human_to_agent: 2.0}
    precision: bfloat16
decide:
  delta: 0.1
  comparisons:
    - {algorithm: pvp_bfloat16, vs: pvp}
    - {algorithm: pvp_2to1_bfloat16, vs: pvp_2to1}
