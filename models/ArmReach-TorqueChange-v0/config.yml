env_id: MinJerk/ArmReach-TorqueChange-v0
preset: MinJerk/ArmReach-TorqueChange-v0
seed: 0
n_timesteps: 500000
env_kwargs: {}
hyperparams:
  policy: MlpPolicy
  n_timesteps: 500000.0
  n_envs: 16
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  n_steps: 128
  batch_size: 512
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 0.98
  learning_rate: lin_1e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-3.0)
  init_from: models/ArmReach-v0
  critic_warmup: 100000.0
  train_env_kwargs:
    terminal_weight: 1000.0
  env_id: MinJerk/ArmReach-TorqueChange-v0
run:
  eval_freq: 50000
  eval_episodes: 20
  checkpoint_freq: 100000
