# A generic SAC baseline in the rl-baselines3-zoo format: SB3's SAC with its MlpPolicy (a
# squashed Gaussian actor and twin critics), zoo keys only, one block per task it is shipped for.
#   python -m rl_zoo3.train --algo sac --env MinJerk/PointReach1D-v0 --gym-packages envs \
#       --conf-file hyperparams/sac.yml -f runs/zoo --seed 0 --eval-freq -1 --num-threads 1
# What the settings answer (docs/generic_learners.md):
# - the return spans five orders of magnitude: the reward is normalised (VecNormalize);
# - the tasks are a fixed 50-step horizon meant undiscounted and end by termination: gamma 1;
# - the optimal command uses |a| <= 0.47 of the box on the point mass (0.094 on the arm), and
#   noise on the last commands is punished through the terminal term: exploration is gSDE
#   started small (log_std_init -3), also during the warm-up (no uniform actions over the box),
#   and the entropy target is low (the noise SAC keeps is a few percent of the box);
# - SAC's defaults run one gradient step per environment step, about 25 steps/s on one thread
#   here; 4 copies per gradient step and [64, 64] networks run about 210 steps/s, so 140k steps
#   take about 11 minutes.
# The shipped runs are models/sac/<id without namespace>/ (agents: `sac`).
default: &default
  policy: MlpPolicy
  n_timesteps: !!float 1.4e5
  n_envs: 4
  normalize: "{'norm_obs': False, 'norm_reward': True}"
  gamma: 1.0
  learning_rate: lin_1e-3
  buffer_size: 200000
  batch_size: 256
  learning_starts: 2000
  train_freq: 1
  gradient_steps: 1
  tau: 0.01
  ent_coef: auto_0.01
  target_entropy: -3.0
  use_sde: True
  use_sde_at_warmup: True
  sde_sample_freq: 4
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-3.0)"

MinJerk/PointReach1D-v0:
  <<: *default

MinJerk/PointReach2D-v0:
  <<: *default
  target_entropy: -6.0

# The arm: two actuators, an observation of angles, activations and hand state (normalised).
MinJerk/ArmReach-v0:
  <<: *default
  target_entropy: -6.0
  normalize: "{'norm_obs': True, 'norm_reward': True}"
