suite: paper-replication
run_id: button-press-topdown-v3.pvp_2to1.recorded.s2-5695573619
algorithm_name: pvp_2to1
human_name: recorded
task: button-press-topdown-v3
seed: 2
budget:
  env_steps: 10000
  eval_every: 2000
  eval_episodes: 10
  human_steps: null
  horizon: null
  end_on_success: true
algorithm:
  algo: pvp_reweight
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
  ratio:
    mode: fixed
    human_to_agent: 2.0
  apply: sample
human:
  model: dataset
  dataset: pvp-imperfect-v0
  online: null
  content_hash: c876d81ea9a84ce48912873ec8ac12dd486282d79608c6d2ef54368c061bf792
benchsuite: 0.1.0
