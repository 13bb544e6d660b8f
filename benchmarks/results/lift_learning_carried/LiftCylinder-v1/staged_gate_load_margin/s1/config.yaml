train_config:
  env: grasp_env/LiftCylinder-v1
  timesteps: 1500000
  seed: 1
  n_envs: null
  run_dir: runs/lift_scratch/gate_load_margin_s1
  resume: null
  eval_freq: 100000
  eval_episodes: 50
  checkpoint_freq: 100000
  hyperparams: agents/hyperparams/ppo_lift_staged.yml
  hp: []
  env_kwargs:
  - lift_gate="load_margin"
  - lift_gate_margin=0.0
  vec_env: subproc
  device: cpu
  torch_threads: 1
  progress_bar: false
  verbose: 1
  init_policy: null
  freeze_actor_steps: 0
  bc_weight: 0.0
  bc_batches: 16
resolved:
  env_id: grasp_env/LiftCylinder-v1
  n_envs: 4
  timesteps: 1500000
  seed: 1
  env_kwargs:
    lift_gate: load_margin
    lift_gate_margin: 0.0
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    gamma: 0.99
  train_env_seed: 100000
  validation_seed: 10000100000
  start_states:
    bank: start_states.pkl
    episodes: 32
    every: 2
    schedule:
      plain_fraction: 0.25
      threshold: 0.5
      window: 20
      step: 5
      span: 10
      initial_frontier: null
      stages:
      - below: 25
        step: 2
        span: 6
    wraps: training envs only
hyperparameters:
  n_envs: 4
  n_timesteps: 10000000.0
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: 0.0003
  clip_range: 0.2
  target_kl: 0.03
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    gamma: 0.99
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-1.0, ortho_init=True)
  start_states:
    episodes: 32
    every: 2
    plain_fraction: 0.25
    threshold: 0.5
    window: 20
    step: 5
    span: 10
    stages:
    - below: 25
      step: 2
      span: 6
