name: precision
description: >-
  Does PVP's bfloat16 update change the bench's figures? The bench (its tasks, seeds, budget
  and human) with pvp and pvp_2to1 once more under `precision: bfloat16`: the update's matrix
  products in bfloat16, the weights, Adam and the losses in float32 (docs/algorithms.md,
  "Speed"). Each bfloat16 label against its float32 one, paired by seed. Its final
  evaluation plays 10 goals, as the bench's did when it ran. 90 runs, committed in
  baselines/precision; the 30 bfloat16 ones took 23 min on 2 cores.
extends: bench.yaml
budget:
  # the final evaluation of 10 goals that its committed runs played (baselines/precision);
  # the bench's 50 would change every run's id
  final_eval_episodes: null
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
