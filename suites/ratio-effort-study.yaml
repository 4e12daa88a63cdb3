name: ratio-effort-study
description: >-
  Success against human effort: the ratio schedule of PVP-reweight (fixed, or scheduled from a
  start to an end ratio with a shape) searched for the Pareto front of final success (max)
  and human steps (min), on the ratio study's tasks, seeds, human and budget. No pruning:
  Optuna does not prune multi-objective studies.
extends: base/meta-world.yaml
seeds: 2
tasks: [reach-v3, button-press-topdown-v3]
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  pvp_reweight: {algo: pvp_reweight}
study:
  n_trials: 16
  sampler: {type: tpe, seed: 0}
  objectives:
    - {metric: final_success, direction: maximize}
    - {metric: human_steps, direction: minimize}
  pruner: {type: none}
  params:
    ratio.mode: {type: categorical, choices: [fixed, scheduled]}
    ratio.human_to_agent: {type: float, low: 0.5, high: 8.0, log: true, when: {ratio.mode: fixed}}
    ratio.start: {type: float, low: 1.0, high: 8.0, log: true, when: {ratio.mode: scheduled}}
    ratio.end: {type: float, low: 0.25, high: 2.0, log: true, when: {ratio.mode: scheduled}}
    ratio.shape: {type: categorical, choices: [linear, cosine, exponential, step], when: {ratio.mode: scheduled}}
