name: metadrive-driver-tolerance
description: >-
  Which tolerance of the simulated driver PVP4Real learns best with on MetaDrive. The driver
  of metadrive-pvp4real.yaml (the density rule at 0.05, drawn takeover actions, MetaDrive's
  expert centred on its raw mean) at three floors on the expert's std (steering, throttle):
  a stricter one (0.05, 0.2), PVP4Real's own std (0.136, 0.458, the anchor that suite
  ships) and a looser one (0.3, 0.9). docs/tasks.md gives each floor's takeover rate on
  stand-in agents. PVP4Real's learner settings, its products in bfloat16 (about a third of
  float32's time a run; on MetaDrive the two could not be told apart at 3 seeds), 3 seeds,
  25,000 steps, 50 final scenarios. No verdict: it measures learning and human effort per
  floor. 9 runs, about 50 min on 2 cores. Needs the metadrive extra.
seeds: 3
budget:
  env_steps: 25000
  eval_every: 5000
  eval_episodes: 10
  final_eval_episodes: 50
tasks: [metadrive-safe-v0]
humans:
  floor_strict:
    {model: simulated, rule: density, std_floor: [0.05, 0.2], takeover_action: sample,
     gaussian_mean: raw}
  floor_pvp4real:
    {model: simulated, rule: density, std_floor: [0.136, 0.458], takeover_action: sample,
     gaussian_mean: raw}
  floor_loose:
    {model: simulated, rule: density, std_floor: [0.3, 0.9], takeover_action: sample,
     gaussian_mean: raw}
algorithms:
  pvp4real:
    algo: pvp
    form: pvp4real
    bc_coef: 1.0
    batch_size: 1024
    learning_starts: 10
    precision: bfloat16
