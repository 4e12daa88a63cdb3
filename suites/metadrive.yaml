name: metadrive
description: >-
  The source paper's own environment: PVP against PVP_reweight 2:1 on MetaDrive's safe
  driving task (the PVP reference's settings: 50 training scenarios from seed 100, traffic
  density 0.06, out of route ends the episode, horizon 1500; evaluated on 10 held-out
  scenarios from seed 1000), with a simulated driver that takes over when MetaDrive's PPO
  expert gives the agent's action a density below 0.05, and errs (epsilon 0.05) and misses
  (kappa 0.1) as the bench's human does. Both use the shipped PVP settings
  (`{algo: pvp}`'s defaults: PVP4Real's form, BC weight 20). Needs the metadrive extra (make install installs it).
seeds: 3
budget:
  env_steps: 25000
  eval_every: 5000
  eval_episodes: 10
tasks: [metadrive-safe-v0]
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  pvp: {algo: pvp}
  pvp_2to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
