name: smoke
description: the smallest real suite, a first look (make smoke), four short runs on reach-v3 and their leaderboard
seeds: 1
budget:
  env_steps: 1000
  eval_every: 500
  eval_episodes: 3
  end_on_success: true
tasks: [reach-v3]
humans:
  careful: {model: simulated}
algorithms:
  pvp: {algo: pvp}
  pvp_2to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
  bc: {algo: bc, demo_steps: 500}
  expert: {algo: expert}
