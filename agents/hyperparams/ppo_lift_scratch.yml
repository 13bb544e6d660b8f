# PPO from scratch on the lift tasks (no demonstration actions, no cloned start), keyed by
# env id like ppo.yml (same format and parser: python -m train --hyperparams
# agents/hyperparams/ppo_lift_scratch.yml). Physics: the lift tasks on 4 ms x 10 substeps
# (the same 40 ms control step as v0), the physics of the registered -v1 ids
# (grasp_env.LIFT_V1_PHYSICS). It misses the lift fidelity bar (the scripted reference lifts
# 5.0 [2.0, 8.0] points more cylinders than on v0 and drops 1.7x as many pyramids:
# docs/v1_physics.md), so these runs' results are Lift v1 results, not comparable with Lift v0.
#  - the keys grasp_env/LiftCylinder-v1 and LiftPyramid-v1: the registered -v1 ids, which
#    carry the physics themselves;
#  - the keys grasp_env/LiftCylinder-v0 and LiftPyramid-v0: the same settings on the v0 ids
#    with the physics as env_kwargs (timestep 0.004, frame_skip 10), the same env step for
#    step (tests/test_v1_ids.py); the runs started before the -v1 ids were registered, and
#    their archived configs, name these keys.
# The settings:
#  - the hold tasks' recipe (4 workers x 512 steps, minibatches of 256, 10 epochs, gamma 0.99,
#    lambda 0.95, clip 0.2, [256, 256] tanh actor and critic, log std -1);
#  - target_kl 0.03 stops an update's epochs early so every update stays inside PPO's trust
#    region (median approx_kl <= 0.05, clip fraction <= 0.3 by python -m eval.trust_region);
#  - a constant learning rate: runs are resumed towards a budget of up to 1e7 steps, and a
#    linear decay would tie the schedule to one budget.
#  - start_states: a reset-state curriculum on the training envs only (docs/curriculum.md):
#    each worker starts 75 % of its episodes from states of 32 successful scripted reference
#    episodes (every 5th step; no reference action is used), first at their last states
#    (object lifted), its frontier moving back 5 steps once 50 % of its last 20 episodes from
#    the frontier window [frontier, frontier + 10] succeeded; validation and evaluation stay
#    the plain registered id. --hp start_states=null trains without it.
grasp_env/LiftCylinder-v1: &lift_scratch
  n_envs: 4
  n_timesteps: !!float 1e7
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: !!float 3e-4
  clip_range: 0.2
  target_kl: 0.03
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    gamma: 0.99
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-1.0, ortho_init=True)"
  start_states:
    episodes: 32
    every: 5
    plain_fraction: 0.25
    threshold: 0.5
    window: 20
    step: 5
    span: 10
grasp_env/LiftPyramid-v1:
  <<: *lift_scratch
grasp_env/LiftCylinder-v0: &lift_scratch_v0
  <<: *lift_scratch
  env_kwargs:
    timestep: 0.004
    frame_skip: 10
grasp_env/LiftPyramid-v0:
  <<: *lift_scratch_v0
