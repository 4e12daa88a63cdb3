name: bench-fresh-seeds
description: >-
  The bench once more on five seeds it never ran (5-9): a new design with one look, so its
  verdicts test the committed bench's again on independent seeds, each at its stated error
  rate. Beside the bench's seeds 0-4 it gives the bench at 10 seeds per cell, and the cost of
  a seed measured from a fresh results folder (docs/results.md, "The bench on fresh seeds").
  60 runs.
extends: bench.yaml
seeds: [5, 6, 7, 8, 9]
