bc_config:
  dataset: grasp_env/LiftCylinder-markov-randhand-v0
  run_dir: /work/hsz_runs/bc
  datasets_path: null
  hyperparams: agents/hyperparams/ppo.yml
  hp: []
  epochs: 60
  batch_size: 256
  learning_rate: 0.001
  val_fraction: 0.1
  successes_only: true
  dagger_rounds: 5
  dagger_episodes: 40
  noise_episodes: 0
  noise_std: 0.1
  dagger_epochs: 30
  dagger_beta: 0.5
  expert: null
  obs_std_floor: 0.01
  input_noise: 0.0
  seed: 0
  torch_threads: 1
resolved:
  env_id: grasp_env/LiftCylinder-v0
  env_kwargs:
    hand_length_range:
    - 0.159
    - 0.205
    hand_breadth_range:
    - 0.069
    - 0.095
  seed: 0
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    gamma: 0.99
hyperparameters:
  n_envs: 4
  n_timesteps: 200000.0
  policy: MlpPolicy
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_5e-5
  clip_range: 0.2
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    gamma: 0.99
  policy_kwargs: dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), activation_fn=nn.Tanh,
    log_std_init=-4.0, ortho_init=True)
  target_kl: 0.02
