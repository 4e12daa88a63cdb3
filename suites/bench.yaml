name: bench
description: >-
  What `make bench` runs: every algorithm on three Meta-World tasks of rising difficulty,
  three seeds, one slightly imperfect simulated human (epsilon 0.05, kappa 0.1), 10,000 env
  steps per run. Measured wall time: 56.5 min (3,393 s) on 2 cores, 2026-12-14.
extends: base/meta-world.yaml
humans:
  imperfect: {model: simulated, epsilon: 0.05, kappa: 0.1}
algorithms:
  # The PVP family shares one backbone: PVP-TD3 with the reference code's BC term on the
  # human samples (bc_coef 20). The paper's form (bc_coef 0) learns only reach here; see
  # docs/algorithms.md, "Learning".
  pvp: {algo: pvp, bc_coef: 20}
  pvp_2to1: {algo: pvp_reweight, bc_coef: 20, ratio: {mode: fixed, human_to_agent: 2.0}}
  pvp_sched: {algo: pvp_reweight, bc_coef: 20, ratio: {mode: scheduled, start: 4.0, end: 1.0, shape: cosine}}
  pvp_adapt: {algo: pvp_reweight, bc_coef: 20, ratio: {mode: adaptive, rule: intervention_rate, min: 1.0, max: 4.0}}
  bc: {algo: bc, demo_steps: 2000}
  hg_dagger: {algo: hg_dagger, initial_demo_steps: 500}
  sirius: {algo: sirius, initial_demo_steps: 500}
  expert: {algo: expert}
  td3: {algo: td3}
