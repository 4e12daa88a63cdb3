name: references
description: >-
  The references that see no human, on the bench's tasks, seeds and budget: the scripted
  expert alone (the ceiling, also in the bench) and stock SB3 TD3 on the task's reward (the
  reward-only baseline: 0.00 on all 9 runs of the 2026-12-14 bench at this budget, and 126 s a
  run, so it left the bench).
extends: base/meta-world.yaml
budget:
  # as the bench's
  eval_until_success: true
algorithms:
  expert: {algo: expert}
  td3: {algo: td3}
