# The project's own training options, which scripts/train.py (agents.training.load_hyperparams)
# merges over the blocks of hyperparams/ppo.yml; rl-baselines3-zoo does not read this file.
# - A block keyed by an env id adds options to that id's block of ppo.yml: init_from,
#   init_statistics, critic_warmup, lr_warmup, train_env_kwargs, imitate, imitate_episodes,
#   imitate_iterations, imitate_noise (docs/training.md).
# - Any other key is a preset (scripts/train.py --env ID --preset NAME): it names its `env_id`
#   and is merged over `base`, a block of ppo.yml (`default` or an env id; default: its env_id).
# docs/experiments.md holds what was tried for each recipe.

# Point mass, two stages: with the registered terminal weight 1000 the objective is stiff and
# PPO shapes the movement slowly; stage 1 trains with weight 100 (the same movement ~1% short),
# stage 2 closes the endpoint error on the registered reward at a small learning rate. Both
# stages kick the state (velocity and acceleration, at a step in the first 60% of the movement)
# so that the linear law is right off the rest-to-rest path too, where pushes and jumps go.
PointReach1D-v0-stage1:
  env_id: MinJerk/PointReach1D-v0
  n_timesteps: !!float 6e6
  learning_rate: lin_1e-3
  train_env_kwargs:
    terminal_weight: 100.0
    kick_spread: 0.3
    kick_window: [0.0, 0.6]

MinJerk/PointReach1D-v0:
  init_from: models/PointReach1D-v0-stage1
  critic_warmup: !!float 5e5
  train_env_kwargs:
    kick_spread: 0.3
    kick_window: [0.0, 0.6]

# 2-D and 3-D are the 1-D policy: critic_warmup above n_timesteps fits only a critic to the new
# observation, so the folder is a full run to fine-tune from.
MinJerk/PointReach2D-v0: &from_1d
  init_from: models/PointReach1D-v0
  critic_warmup: !!float 1e6

MinJerk/PointReach3D-v0:
  <<: *from_1d

# Target jump: stage 1 from scratch at weight 300; stage 2 on a fresh reward scale (the copied
# one follows the stiffer returns slowly), with a learning-rate ramp after the critic warm-up.
PointReach2D-TargetJump-v0-stage1:
  env_id: MinJerk/PointReach2D-TargetJump-v0
  n_timesteps: !!float 8e6
  train_env_kwargs:
    terminal_weight: 300.0

MinJerk/PointReach2D-TargetJump-v0:
  init_from: models/PointReach2D-TargetJump-v0-stage1
  init_statistics: false
  critic_warmup: !!float 5e5
  lr_warmup: !!float 5e5
  train_env_kwargs:
    terminal_weight: 10000.0

# Pushes: the 1-D policy reads the event memory ("push", the seen pulse's jerk at the coming
# step) on 1-D pushes (PointReach1D-v0-pushes, 9M steps: its gain on the push grows towards
# cancelling it); the 2-D task is that law on each axis, its commands rescaled to this task's
# action unit, and fits only a critic.
PointReach1D-v0-pushes:
  env_id: MinJerk/PointReach1D-v0
  env_kwargs:
    perturbation: true
  env_wrapper: envs.memory.EventFeatures
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0, state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0, memory_powers=(0,))"
  n_timesteps: !!float 9e6
  learning_rate: lin_3e-4
  init_from: models/PointReach1D-v0
  critic_warmup: !!float 5e5

MinJerk/PointReach2D-Perturbed-v0:
  init_from: models/PointReach1D-v0-pushes
  critic_warmup: !!float 1e6

# The cost-order experiment: the 1-D task with acceleration (n = 2) or snap (n = 4) as action
# and cost. n = 2 keeps the one-stage recipe of the default block (MlpPolicy, 12M steps).
PointReach1D-v0-order2:
  env_id: MinJerk/PointReach1D-v0
  base: default
  env_kwargs:
    cost_order: 2

# n = 4 trains the two stages of the jerk task at smaller learning rates and log_std -4 (snap
# noise at -2 costs ~20000 in the terminal term).
PointReach1D-v0-order4-stage1:
  env_id: MinJerk/PointReach1D-v0
  env_kwargs: &order4
    cost_order: 4
  policy_kwargs: &order4_policy "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-4.0, state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0)"
  n_timesteps: !!float 6e6
  learning_rate: lin_1e-4
  train_env_kwargs:
    terminal_weight: 100.0

PointReach1D-v0-order4:
  env_id: MinJerk/PointReach1D-v0
  env_kwargs: *order4
  policy_kwargs: *order4_policy
  init_from: models/PointReach1D-v0-order4-stage1
  critic_warmup: !!float 5e5
  learning_rate: lin_3e-5

# Arm, two stages: stage 1 on the registered terminal weight 100, stage 2 with the
# training-only weight 1000, which presses the hand to the 5 mm bar.
ArmReach-v0-stage1:
  env_id: MinJerk/ArmReach-v0
  n_timesteps: !!float 5.5e6
  learning_rate: lin_5e-4
  train_env_kwargs: {}

MinJerk/ArmReach-v0:
  init_from: models/ArmReach-v0-stage1
  critic_warmup: !!float 2e5
  train_env_kwargs:
    terminal_weight: 1000.0

# The arm variants, two stages with no analytic teacher: the target-jump arm's memoryless gain
# actor from scratch (ArmReach-TargetJump-v0-stage1, below), then on each variant the event
# memory (ppo.yml's env_wrapper; its gains start at 0), a critic warm-up with the actor frozen,
# a ramp of the learning rate and PPO at the training-only weight 1000.
MinJerk/ArmReach-TargetJump-v0: &arm_variant
  init_from: models/ArmReach-TargetJump-v0-stage1
  critic_warmup: !!float 2e5
  lr_warmup: !!float 2e5
  train_env_kwargs:
    terminal_weight: 1000.0

MinJerk/ArmReach-Perturbed-v0:
  <<: *arm_variant

# The target-jump arm's gain actor from scratch: stage 1 of both arm variants.
ArmReach-TargetJump-v0-stage1: &arm_gain
  env_id: MinJerk/ArmReach-TargetJump-v0
  base: default
  policy: agents.policies.ArmGainPolicy
  n_timesteps: !!float 5e6
  n_envs: 16
  n_steps: 128
  batch_size: 512
  learning_rate: lin_5e-4
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-3.0, state_dependent_std=True, time_features=16, time_scaling=1.0)"
  train_env_kwargs:
    terminal_weight: 1000.0

# An experiment, not the `ppo` row: the gain actor cloned from the `informed` agent (200
# episodes of its commands with noise 0.05), then PPO (a critic warm-up with the actor frozen,
# a ramp of the learning rate, weight 1000, log_std -5).
ArmReach-TargetJump-v0-clone: &arm_clone
  <<: *arm_gain
  n_timesteps: !!float 1e6
  learning_rate: lin_5e-5
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-5.0, state_dependent_std=True, time_features=16, time_scaling=1.0)"
  imitate: informed
  imitate_episodes: 200
  critic_warmup: !!float 2e5
  lr_warmup: !!float 2e5

ArmReach-Perturbed-v0-clone:
  <<: *arm_clone
  env_id: MinJerk/ArmReach-Perturbed-v0

# The competing costs (envs.costs). The variance point mass has the 1-D recipe's two stages
# from scratch (stage 1 at training-only weight 100, twice as long); the torque-change arm
# fine-tunes the ArmReach-v0 policy on the new cost after a critic warm-up, at its
# training-only weight 1000.
PointReach1D-Variance-v0-stage1:
  env_id: MinJerk/PointReach1D-Variance-v0
  base: MinJerk/PointReach1D-v0
  n_timesteps: !!float 12e6
  learning_rate: lin_1e-3
  train_env_kwargs:
    terminal_weight: 100.0

MinJerk/PointReach1D-Variance-v0:
  init_from: models/PointReach1D-Variance-v0-stage1
  critic_warmup: !!float 5e5

MinJerk/ArmReach-TorqueChange-v0:
  init_from: models/ArmReach-v0
  critic_warmup: !!float 1e5
  train_env_kwargs:
    terminal_weight: 1000.0
