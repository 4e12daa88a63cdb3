name: metadrive-pvp4real
description: >-
  PVP4Real's simulated-human experiment on MetaDrive (metadriverse/pvp4real, commit 157c006,
  train_pvp_metadrive_fakehuman.py). Its driver: the density rule at 0.05, takeover actions
  drawn from the expert's Gaussian, no mistakes and no misses. Its expert cannot be shipped
  (the repository has no license): MetaDrive's own stands in, its std floored at that of
  PVP4Real's checkpoint (0.136 steering, 0.458 throttle), so it judges and draws as
  tolerantly; its Gaussian is centred on the expert's raw mean, as the authors' driver's.
  The final evaluation plays 50 scenarios, where the curve's points play 10
  (docs/suites.md, "The final evaluation's size"). Its learner settings: PVP4Real's form,
  BC weight 1.0, batch 1,024, learning starts 10. The three methods its scripts run with that driver: PVP4Real, HG-DAgger (the
  masked BC term alone, the driver in the loop) and BC (the driver in control throughout,
  12,500 BC steps at PVP4Real's batch and step size). The authors' expert is one --set away:
  humans.pvp4real_driver.expert={checkpoint: PATH}. Needs the metadrive extra.
seeds: 7  # the fewest that can decide its two comparisons (benchsuite validate says so)
budget:
  env_steps: 25000
  eval_every: 5000
  eval_episodes: 10
  final_eval_episodes: 50
tasks: [metadrive-safe-v0]
humans:
  pvp4real_driver:
    model: simulated
    rule: density
    std_floor: [0.136, 0.458]
    takeover_action: sample
    gaussian_mean: raw
algorithms:
  pvp4real: {algo: pvp, form: pvp4real, bc_coef: 1.0, batch_size: 1024, learning_starts: 10}
  hg_dagger:
    {algo: pvp, form: pvp4real, bc_coef: 1.0, q_coef: 0.0, batch_size: 1024, learning_starts: 10}
  bc:
    algo: bc
    demo_steps: 25000
    demo_until_success: false
    learning_rate: 0.0001
    batch_size: 1024
    updates_per_fit: 2500  # a fit every 5,000 steps: 12,500 in all, as PVP4Real's actor (policy delay 2)
decide:
  delta: 0.1
  comparisons:
    - {algorithm: pvp4real, vs: hg_dagger}
    - {algorithm: pvp4real, vs: bc}
