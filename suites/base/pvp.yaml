# The shipped PVP family on the shared Meta-World setting: PVP-TD3 (1:1) and PVP_reweight at
# the paper's 2:1. `{algo: pvp}` is the shipped PVP: its defaults are the settings that
# suites/pvp-forms.yaml chose (PVP4Real's form, BC weight 20; docs/algorithms.md, "Choosing
# the shipped settings"), and every shipped suite takes them from there.
extends: meta-world.yaml
algorithms:
  pvp: {algo: pvp}
  pvp_2to1: {algo: pvp_reweight, ratio: {mode: fixed, human_to_agent: 2.0}}
