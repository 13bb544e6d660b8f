# Evaluations behind the README's main results table, on the v1 ids (`make results`; `make
# demo` runs it with fewer episodes):
#   python -m eval.suite agents/baselines/manifest.yml --out outputs/results_v1
# The v0 ids' table: agents/baselines/manifest_v0.yml (`make results-v0`).
# Held-out seeds: episode i uses 2e10 + seed*1e6 + i, disjoint from training and validation.
episodes: 200
seed: 0
runs:
  - {env: grasp_env/GraspCylinder-v1, agent: ppo, label: PPO,
     checkpoint: agents/baselines/GraspCylinder-v1, plots: true, video: 1}
  - {env: grasp_env/GraspCylinder-v1, agent: scripted}
  - {env: grasp_env/GraspCylinder-v1, agent: half_tension}
  - {env: grasp_env/GraspCylinder-v1, agent: max_squeeze}
  - {env: grasp_env/GraspCylinder-v1, agent: random}
  - {env: grasp_env/GraspPyramid-v1, agent: ppo, label: PPO,
     checkpoint: agents/baselines/GraspPyramid-v1, plots: true, video: 1}
  - {env: grasp_env/GraspPyramid-v1, agent: scripted}
  - {env: grasp_env/GraspPyramid-v1, agent: half_tension}
  - {env: grasp_env/GraspPyramid-v1, agent: max_squeeze}
  - {env: grasp_env/GraspPyramid-v1, agent: random}
  # PPO from scratch with the staged reset-state curriculum (agents/hyperparams/
  # ppo_lift_staged.yml), seed 0 of three, picked by validation (docs/lift_learning.md). The
  # LiftPyramid-v1 learned baseline comes from the lift-learning work.
  - {env: grasp_env/LiftCylinder-v1, agent: ppo, label: PPO (from scratch),
     checkpoint: agents/baselines/LiftCylinder-v1, plots: true, video: 1}
  - {env: grasp_env/LiftCylinder-v1, agent: scripted_lift}
  - {env: grasp_env/LiftPyramid-v1, agent: scripted_lift}
