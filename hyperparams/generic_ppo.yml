# A generic PPO baseline in the rl-baselines3-zoo format: SB3's PPO with its MlpPolicy (a tanh
# [64, 64] actor and critic, a state-independent Gaussian noise), zoo keys only, one block per
# task it is shipped for. The settings are those docs/generic_learners.md measured on
# PointReach1D-v0: gamma = GAE lambda = 1 (an undiscounted 50-step horizon), a reward normaliser,
# a small initial noise (sigma 0.14) and a learning rate decaying linearly to 0 over the budget.
#   python -m rl_zoo3.train --algo ppo --env MinJerk/PointReach1D-v0 --gym-packages envs \
#       --conf-file hyperparams/generic_ppo.yml -f runs/zoo --seed 0 --eval-freq -1
# The shipped runs are models/generic_ppo/<id without namespace>/ (agents: `generic_ppo`).
default: &default
  policy: MlpPolicy
  n_timesteps: !!float 2.4e6
  n_envs: 16
  n_steps: 256
  batch_size: 1024
  gamma: 1.0
  gae_lambda: 1.0
  learning_rate: lin_1e-3
  normalize: "{'norm_obs': False, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0)"

MinJerk/PointReach1D-v0:
  <<: *default

MinJerk/PointReach2D-v0:
  <<: *default

# The arm's observation mixes angles, activations and hand state: observations are normalised.
MinJerk/ArmReach-v0:
  <<: *default
  normalize: "{'norm_obs': True, 'norm_reward': True}"
