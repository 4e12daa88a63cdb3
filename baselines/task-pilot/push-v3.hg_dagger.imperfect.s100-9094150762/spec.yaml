suite: task-pilot
run_id: push-v3.hg_dagger.imperfect.s100-9094150762
algorithm_name: hg_dagger
human_name: imperfect
task: push-v3
seed: 100
budget:
  env_steps: 10000
  eval_every: 2000
  eval_episodes: 10
  human_steps: null
  horizon: null
  end_on_success: true
algorithm:
  algo: hg_dagger
  hidden:
  - 256
  - 256
  learning_rate: 0.001
  batch_size: 256
  updates_per_fit: 1000
  initial_demo_steps: 500
  demo_until_success: true
  refit_every: 500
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
