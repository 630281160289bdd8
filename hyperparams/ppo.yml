# PPO hyperparameters of minjerk-bench in the rl-baselines3-zoo format: one block per registered
# env id, zoo keys only, so that the zoo trains any of them as it is:
#   python -m rl_zoo3.train --algo ppo --env MinJerk/PointReach1D-v0 --gym-packages envs \
#       --conf-file hyperparams/ppo.yml
# scripts/train.py merges hyperparams/recipes.yml over these blocks (warm starts, critic warm-up,
# training-only reward weights, behaviour cloning, the stage-1 and cost-order presets).
# docs/training.md explains the keys; docs/experiments.md holds what was tried.
default: &default
  policy: MlpPolicy
  n_timesteps: !!float 12e6
  n_envs: 64
  normalize: "{'norm_obs': False, 'norm_reward': True}"
  n_steps: 125
  batch_size: 2000
  n_epochs: 10
  gamma: 1.0
  gae_lambda: 0.98
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)"

# One network shared by the axes whose actor is a time-varying linear feedback law (the form of
# the LQ optimum), its gains divided by powers of the time to go; state-dependent noise.
# Stage 2 of two: recipes.yml starts it from PointReach1D-v0-stage1 (training-only weight 100).
MinJerk/PointReach1D-v0: &axes
  <<: *default
  policy: agents.policies.AxisSharedPolicy
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0, state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0)"
  n_timesteps: !!float 3e6
  learning_rate: lin_1e-4

# The 1-D policy: each axis moves as the 1-D reach scaled by its start fraction, so it scores the
# 1-D jerk_ratio. recipes.yml starts from it and fits only the critic (the actor never learns).
MinJerk/PointReach2D-v0: &from_1d
  <<: *axes
  n_timesteps: !!float 5e5

MinJerk/PointReach3D-v0:
  <<: *from_1d

# The target-jump policy reads the event memory of envs.memory.EventFeatures (derived from
# past observations and the policy's own actions): "hedge" (the reach's start direction until
# the jump is seen) and "jumped" (1 once it is). The gain actor gains the memory blocks as the state (memory_powers: their time-to-go
# powers) and its clock reads the globals (memory_globals).
# Stage 2 of two (recipes.yml: from PointReach2D-TargetJump-v0-stage1, a fresh reward scale,
# critic warm-up, a ramp of the learning rate, training-only weight 10000).
MinJerk/PointReach2D-TargetJump-v0:
  <<: *axes
  env_wrapper: envs.memory.EventFeatures
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0, state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0, memory_powers=(3,), memory_globals=1)"
  n_timesteps: !!float 3e6
  learning_rate: lin_1e-3

# The pushes read the event memory of envs.memory.EventFeatures ("push": the seen pulse's jerk
# at the coming step, in units of the optimal reach's peak jerk), gained as the state
# (memory_powers=(0,)). recipes.yml starts from the 1-D policy trained on 1-D pushes with it
# (PointReach1D-v0-pushes) and fits only a critic.
MinJerk/PointReach2D-Perturbed-v0:
  <<: *axes
  env_wrapper: envs.memory.EventFeatures
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0, state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0, memory_powers=(0,))"
  n_timesteps: !!float 5e5

# The arm (MuJoCo, a DummyVecEnv of copies): its observation mixes angles, activations and hand
# state, so observations are normalised. Stage 2 of two (recipes.yml: from ArmReach-v0-stage1).
MinJerk/ArmReach-v0: &arm
  <<: *default
  n_timesteps: !!float 2.5e6
  n_envs: 16
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 128
  batch_size: 512
  learning_rate: lin_1e-4
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-3.0)"

# The arm's gain actor (raw observations: its gains act on them), with a small exploration
# noise, reading the event memory (envs.arm_memory: the hedge and the jump flag). Stage 2 of two:
# recipes.yml starts it from ArmReach-TargetJump-v0-stage1 (from scratch, memoryless).
MinJerk/ArmReach-TargetJump-v0: &arm_gain
  <<: *arm
  n_timesteps: !!float 1e6
  policy: agents.policies.ArmGainPolicy
  env_wrapper: envs.arm_memory.ArmEventFeatures
  normalize: "{'norm_obs': False, 'norm_reward': True}"
  learning_rate: lin_5e-5
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-5.0, state_dependent_std=True, time_features=16, time_scaling=1.0, memory=('hedge', 'jumped'))"

# The target-jump arm's stage 1 fine-tuned on the pushes (recipes.yml), reading the push memory.
MinJerk/ArmReach-Perturbed-v0:
  <<: *arm_gain
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-5.0, state_dependent_std=True, time_features=16, time_scaling=1.0, memory=('push',))"

# The least-endpoint-variance point mass (envs.costs): the 1-D recipe, stage 2 of two
# (recipes.yml: from PointReach1D-Variance-v0-stage1).
MinJerk/PointReach1D-Variance-v0:
  <<: *axes

# The minimum torque-change arm: the ArmReach-v0 policy (recipes.yml) fine-tuned on the
# torque-change reward.
MinJerk/ArmReach-TorqueChange-v0:
  <<: *arm
  n_timesteps: !!float 5e5
