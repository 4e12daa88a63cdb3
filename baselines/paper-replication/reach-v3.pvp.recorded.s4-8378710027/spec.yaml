suite: paper-replication
run_id: reach-v3.pvp.recorded.s4-8378710027
algorithm_name: pvp
human_name: recorded
task: reach-v3
seed: 4
budget:
  env_steps: 10000
  eval_every: 2000
  eval_episodes: 10
  human_steps: null
  horizon: null
  end_on_success: true
algorithm:
  algo: pvp
  hidden:
  - 256
  - 256
  learning_rate: 0.0001
  batch_size: 128
  gamma: 0.99
  tau: 0.005
  buffer_size: 50000
  learning_starts: 100
  policy_delay: 2
  target_noise: 0.2
  target_noise_clip: 0.5
  proxy_coef: 1.0
  q_bound: 1.0
  gradient_steps: 1
  action_reg: 0.001
  bc_coef: 20.0
  log_every: 100
human:
  model: dataset
  dataset: pvp-imperfect-v0
  online: null
  content_hash: 7345587027a5ea8f14ce445f1c7baab369f2e05b6b6cd8974e5b32e8e94ef0b4
benchsuite: 0.1.0
