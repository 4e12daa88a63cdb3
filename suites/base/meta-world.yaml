# The shared setting of the shipped Meta-World suites (bench, ratio-sensitivity, human-noise).
# Three tasks of rising difficulty: reach (move the hand to a point), button-press-topdown
# (reach, then push down), pick-place (grasp, lift and carry: the gripper matters).
# 10,000 env steps per run, 6 evaluation points on the 10 fixed goals of each task; training
# episodes end at their first success (more goals per budget; see docs/algorithms.md).
seeds: 3
budget:
  env_steps: 10000
  eval_every: 2000
  eval_episodes: 10
  end_on_success: true
tasks: [reach-v3, button-press-topdown-v3, pick-place-v3]
