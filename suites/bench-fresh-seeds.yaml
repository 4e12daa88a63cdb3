name: bench-fresh-seeds
description: >-
  The bench once more on five seeds it never ran (5-9): a new design with one look, so its
  verdicts test the bench's again on independent seeds, each at its stated error rate. It
  gives the cost of a seed measured from a fresh results folder (docs/results.md, "The bench
  on fresh seeds"). Its final evaluation plays 10 goals, as the bench's did when it ran; each
  committed run also keeps its policy's first 50 goals (evaluate-50.json). 60 runs.
extends: bench.yaml
seeds: [5, 6, 7, 8, 9]
budget:
  # the 10 goals its committed runs played (baselines/bench-fresh-seeds); the bench's 50
  # would change every run's id
  final_eval_episodes: null
