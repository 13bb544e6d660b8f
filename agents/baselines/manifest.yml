# Evaluations behind the README's results table (`make demo` runs it with fewer episodes):
#   python -m eval.suite agents/baselines/manifest.yml --out outputs/results
# Held-out seeds: episode i uses 2e10 + seed*1e6 + i, disjoint from training and validation.
episodes: 200
seed: 0
runs:
  - {env: grasp_env/GraspCylinder-v0, agent: ppo, label: PPO,
     checkpoint: agents/baselines/GraspCylinder-v0, plots: true, video: 1}
  - {env: grasp_env/GraspCylinder-v0, agent: scripted}
  - {env: grasp_env/GraspCylinder-v0, agent: half_tension}
  - {env: grasp_env/GraspCylinder-v0, agent: max_squeeze}
  - {env: grasp_env/GraspCylinder-v0, agent: random}
  - {env: grasp_env/GraspPyramid-v0, agent: ppo, label: PPO,
     checkpoint: agents/baselines/GraspPyramid-v0, plots: true, video: 1}
  - {env: grasp_env/GraspPyramid-v0, agent: scripted}
  - {env: grasp_env/GraspPyramid-v0, agent: half_tension}
  - {env: grasp_env/GraspPyramid-v0, agent: max_squeeze}
  - {env: grasp_env/GraspPyramid-v0, agent: random}
  - {env: grasp_env/LiftCylinder-v0, agent: ppo, label: PPO (BC + DAgger start),
     checkpoint: agents/baselines/LiftCylinder-v0, plots: true, video: 1}
  - {env: grasp_env/LiftCylinder-v0, agent: scripted_lift}
  - {env: grasp_env/LiftPyramid-v0, agent: ppo, label: PPO (BC + DAgger start),
     checkpoint: agents/baselines/LiftPyramid-v0, plots: true, video: 1}
  - {env: grasp_env/LiftPyramid-v0, agent: scripted_lift}
