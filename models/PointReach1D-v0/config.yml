env_id: MinJerk/PointReach1D-v0
preset: MinJerk/PointReach1D-v0
seed: 0
n_timesteps: 3000000
env_kwargs: {}
hyperparams:
  policy: agents.policies.AxisSharedPolicy
  n_timesteps: 3000000.0
  n_envs: 64
  normalize: '{''norm_obs'': False, ''norm_reward'': True}'
  n_steps: 125
  batch_size: 2000
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 0.98
  learning_rate: lin_1e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0,
    state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0)
  init_from: models/PointReach1D-v0-stage1
  critic_warmup: 500000.0
  train_env_kwargs:
    kick_spread: 0.3
    kick_window:
    - 0.0
    - 0.6
  env_id: MinJerk/PointReach1D-v0
run:
  eval_freq: 250000
  eval_episodes: 100
  checkpoint_freq: 1000000
