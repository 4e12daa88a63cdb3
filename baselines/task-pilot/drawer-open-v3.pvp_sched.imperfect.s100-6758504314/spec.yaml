suite: task-pilot
run_id: drawer-open-v3.pvp_sched.imperfect.s100-6758504314
algorithm_name: pvp_sched
human_name: imperfect
task: drawer-open-v3
seed: 100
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
    mode: scheduled
    start: 4.0
    end: 1.0
    shape: cosine
    step_at: 0.5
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
