name: ratio-study
description: >-
  The human:agent ratio of PVP-reweight chosen by Optuna instead of by trying three values:
  a log-uniform ratio in [0.5, 8] (TPE, seeded; the paper's 2:1 first), each trial two bench
  tasks x two seeds with the bench's imperfect human and budget, objective the IQM of final
  success; median pruning on the trial's running mean success. `make study` runs it.
extends: base/meta-world.yaml
seeds: 2
tasks: [reach-v3, button-press-topdown-v3]
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  # the shipped PVP settings (base/pvp.yaml); the ratio is searched
  pvp_reweight: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
study:
  n_trials: 12
  objectives: [{metric: final_success, direction: maximize}]
  sampler: {type: tpe, seed: 0}
  pruner: {type: median, n_startup_trials: 3, n_warmup_steps: 6}
  params:
    ratio.human_to_agent: {type: float, low: 0.5, high: 8.0, log: true}
