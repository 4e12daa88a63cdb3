suite: precision
run_id: reach-v3.pvp_2to1_bfloat16.imperfect.s4-5517582673
algorithm_label: pvp_2to1_bfloat16
human_label: imperfect
task: reach-v3
seed: 4
budget:
  env_steps: 10000
  eval_every: 2000
  eval_episodes: 10
  final_eval_episodes: 50
  human_steps: null
  horizon: null
  end_on_success: true
  eval_until_success: true
algorithm:
  algo: pvp_reweight
  form: pvp4real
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
  action_reg: 0.0
  bc_coef: 20.0
  precision: bfloat16
  log_every: 100
  ratio:
    mode: fixed
    human_to_agent: 2.0
  apply: sample
human:
  model: simulated
  epsilon: 0.05
  kappa: 0.1
  false_alarm: 0.0
  rule: direction
  threshold: null
  mistake: uniform
  mistake_scale: 0.5
  mistake_tries: 50
  takeover_steps: 1
  release: after
  release_compliant_steps: 3
  delay: 0
  fatigue: null
benchsuite: 0.1.0
