name: pvp-forms
description: >-
  The study that chose the shipped PVP settings (docs/algorithms.md, "Choosing the shipped
  settings"): PVP's three published forms without a BC term, and PVP4Real's form at BC
  weights 0, 1 (its published weight), 5 and 20, on the bench's tasks, human and budget.
  Screened at seeds 0-2 (54 runs); the finalists confirmed at seeds 0-4 with
  `--set seeds=5` and the finalists' labels (see docs/algorithms.md for the commands).
extends: base/meta-world.yaml
seeds: [0, 1, 2]
budget:
  eval_until_success: true
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  reference: {algo: pvp, form: reference}
  paper: {algo: pvp, form: paper}
  pvp4real_bc0: {algo: pvp, form: pvp4real, bc_coef: 0}
  pvp4real_bc1: {algo: pvp, form: pvp4real, bc_coef: 1}
  pvp4real_bc5: {algo: pvp, form: pvp4real, bc_coef: 5}
  pvp4real_bc20: {algo: pvp, form: pvp4real, bc_coef: 20}
  # stage 2: every cell above ended at 0.0 on pick-place-v3, where the earlier hybrid PVP
  # (with action_reg 1e-3) had learned it; so action_reg joined the grid
  pvp4real_bc1_reg: {algo: pvp, form: pvp4real, bc_coef: 1, action_reg: 0.001}
  pvp4real_bc20_reg: {algo: pvp, form: pvp4real, bc_coef: 20, action_reg: 0.001}
  # stage 3: PVP4Real's published learner settings (BC weight 1, batch 1,024, learning starts
  # 10), those of its MetaDrive results (docs/results.md), on the bench's tasks
  pvp4real_bc1_b1024:
    {algo: pvp, form: pvp4real, bc_coef: 1, batch_size: 1024, learning_starts: 10}
