name: metadrive-replication
description: >-
  The source paper's experiment on its own environment: PVP against PVP_reweight at 2:1, 3:1
  and 4:1, every run trained on one shared dataset of human interventions on MetaDrive. The
  dataset is collected once by PVP4Real with PVP4Real's driver (metadrive-pvp4real.yaml: the
  density rule at 0.05, drawn takeover actions, MetaDrive's expert at PVP4Real's std floor,
  centred on its raw mean); the agents then gather their own data online without further
  human help. PVP4Real's learner settings (batch 1,024), 25,000 env steps, 7 seeds: the
  fewest that can decide three comparisons. The final evaluation plays 50 scenarios, as
  metadrive-pvp4real.yaml's. Every learner, the collecting one too, computes its products in
  bfloat16: a run then takes about a third of float32's time, and on MetaDrive the two could
  not be told apart at 3 seeds (docs/algorithms.md, "Speed"). About 19 minutes a run, two at
  once on 2 cores: some 5 hours. Needs the metadrive extra.
seeds: 7
budget:
  env_steps: 25000
  eval_every: 5000
  eval_episodes: 10
  final_eval_episodes: 50
tasks: [metadrive-safe-v0]
decide: {vs: pvp, delta: 0.1}
datasets:
  pvp4real-driver-v0:
    algorithm: {algo: pvp, form: pvp4real, bc_coef: 1.0, batch_size: 1024, learning_starts: 10, precision: bfloat16}
    human:
      model: simulated
      rule: density
      std_floor: [0.136, 0.458]
      takeover_action: sample
      gaussian_mean: raw
    seed: 0
humans:
  recorded: {model: dataset, dataset: pvp4real-driver-v0}
algorithms:
  pvp: {algo: pvp, form: pvp4real, bc_coef: 1.0, batch_size: 1024, learning_starts: 10, precision: bfloat16}
  pvp_2to1:
    algo: pvp_reweight
    form: pvp4real
    bc_coef: 1.0
    batch_size: 1024
    learning_starts: 10
    precision: bfloat16
    ratio: {mode: fixed, human_to_agent: 2.0}
  pvp_3to1:
    algo: pvp_reweight
    form: pvp4real
    bc_coef: 1.0
    batch_size: 1024
    learning_starts: 10
    precision: bfloat16
    ratio: {mode: fixed, human_to_agent: 3.0}
  pvp_4to1:
    algo: pvp_reweight
    form: pvp4real
    bc_coef: 1.0
    batch_size: 1024
    learning_starts: 10
    precision: bfloat16
    ratio: {mode: fixed, human_to_agent: 4.0}
