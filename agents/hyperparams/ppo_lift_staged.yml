# The shipped lift config: it learns LiftCylinder-v1 on 3 of 3 seeds in 1.5 M steps, and
# agents/baselines/LiftCylinder-v1 is its seed 0 (docs/lift_learning.md).
# PPO from scratch on the lift tasks with a staged reset-state curriculum: the -v1 entries of
# ppo_lift_scratch.yml with one change, start_states (tests/test_start_states.py checks that
# every other key is the same). Same parser: python -m train --hyperparams
# agents/hyperparams/ppo_lift_staged.yml --env grasp_env/LiftCylinder-v1 (or LiftPyramid-v1).
#  - start_states: the bank keeps every 2nd step of the 32 scripted reference episodes (not
#    every 5th), and the schedule is staged (docs/curriculum.md). From the last state (step
#    124) the frontier moves back 5 steps with the window [frontier, frontier + 10], as in
#    ppo_lift_scratch.yml: 124, 119, ..., 29, 24. Before step 25 it moves back 2 steps with
#    the window [frontier, frontier + 6]: 24, 22, ..., 2, 0, so below step 20 the rungs and
#    windows are those of the fine_frontier design run (docs/lift_learning.md, "What the
#    next run should change first"). 75 % state starts, a move once 50 % of a worker's last
#    20 frontier episodes succeeded, as in both.
grasp_env/LiftCylinder-v1: &lift_staged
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
    every: 2
    plain_fraction: 0.25
    threshold: 0.5
    window: 20
    step: 5
    span: 10
    stages:
      - {below: 25, step: 2, span: 6}
grasp_env/LiftPyramid-v1:
  <<: *lift_staged
