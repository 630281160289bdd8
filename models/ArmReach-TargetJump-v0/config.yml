env_id: MinJerk/ArmReach-TargetJump-v0
preset: MinJerk/ArmReach-TargetJump-v0
seed: 0
n_timesteps: 1000000
env_kwargs: {}
hyperparams:
  policy: agents.policies.ArmGainPolicy
  n_timesteps: 1000000.0
  n_envs: 16
  normalize: '{''norm_obs'': False, ''norm_reward'': True}'
  n_steps: 128
  batch_size: 512
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 0.98
  learning_rate: lin_5e-5
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-5.0,
    state_dependent_std=True, time_features=16, time_scaling=1.0, memory=('hedge',
    'jumped'))
  env_wrapper: envs.arm_memory.ArmEventFeatures
  init_from: models/ArmReach-TargetJump-v0-stage1
  critic_warmup: 200000.0
  lr_warmup: 200000.0
  train_env_kwargs:
    terminal_weight: 1000.0
  env_id: MinJerk/ArmReach-TargetJump-v0
run:
  eval_freq: 50000
  eval_episodes: 20
  checkpoint_freq: 100000
