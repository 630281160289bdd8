# PPO hyperparameters of minjerk-bench, in the rl-baselines3-zoo format (keyed by env id).
# `default` is merged under every block; a block may also set `env_kwargs` (passed to the
# environment) and, for presets that are not env ids, `env_id`.
# Train one with:  python scripts/train.py --env MinJerk/PointReach1D-v0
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
  # One-stage training keeps the registered reward weights (the two-stage presets below set
  # training-only ones). Training-only weights
  # (train_env_kwargs) were tried on the 1-D task, 12M steps, seed 0: terminal_weight 1000
  # (registered): endpoint error 0.02% of A, jerk_ratio 1.21; 300: 0.03%, 1.38; 100: 2%, 1.01.

# The point-mass recipe has two stages. With the registered terminal weight 1000 the objective
# is ill-conditioned: every episode starts at rest at the same normalised error, so a 1-D policy
# is in effect one command sequence, and the terminal term's curvature is ~1000x that of the
# jerk cost along the commands that leave the end state alone; PPO's noisy gradients then shape
# the movement only slowly (12M steps of the default: jerk_ratio 1.21). Stage 1 trains with a
# training-only terminal weight 100, whose optimum is nearly the same movement stopping about
# 1% short (1/(1 + 100) of A); stage 2 starts from it on the registered reward at a small
# learning rate, which closes the endpoint error in the stiff directions without reshaping the
# movement.
# The point-mass policy is one network shared by the coordinate axes (agents/policies.py; the
# dynamics and the reward are the same on every axis, so the optimal law is one scalar law per
# axis), whose actor is a time-varying linear feedback law (actor='gain': command = sum_k
# g_k(clock) e^(k) per axis, the gains an MLP of the clock with 16 Fourier features: the form of
# the LQ optimum), with a state-dependent exploration noise (a learned per-axis offset to
# log_std; with SB3's state-independent noise PPO shrinks the noise everywhere to protect the
# terminal term, sigma ~ 0.003, and then learns slowly; 2-D, seed 0: 21% error after 3M steps
# with it, 1.4% with the state-dependent noise).
# 1-D (since the third session of 2026-12-16) also divides the gains by powers of the time to go
# (time_scaling=1.0: g_k / (tau + 1)^(n-k), the form of Hoff & Arbib's re-planning law), which
# halves stage 1: 6M steps at lin_1e-3; stage 2: 500k steps of critic warm-up, then 3M in all
# at lin_1e-4. Seeds 0, 1, 2 (100 held-out episodes): stage 1 1.003, 1.031, 1.041 J* at 1.5%,
# 1.3%, 1.9% of A; stage 2 1.040, 1.060, 1.077 J* at 0.21%, 0.12%, 0.18%, success 100% each.
# Before it 1-D used SB3's MlpPolicy (12M + 3M steps: seed 0 1.051, 0.09%; seed 2 1.414, 2.4%,
# success 46%: its stage 1 had not converged, 5.3% of A at 1.36 J*).
# 2-D trained on its own before (the policies shipped until the third session of 2026-12-17):
# the gain actor without the time scaling, stage 1 of 12M steps (weight 100), stage 2 of 3M at
# lin_1e-4: seed 0 stage 1 1.053, 1.6%; stage 2 1.0998, 0.018%, success 100% (seeds 1, 2: 1.088,
# 1.038); 3-D from it (critic warm-up 1M, 4M steps at lin_5e-5, 256 copies, batch 8000): 1.097,
# 0.064%. The 1-D recipe (time scaling, 6M + 3M) trained on 2-D itself was not adopted: seed 0
# 1.016, 2.3% after stage 1 and 1.074, 0.20%, 100% after stage 2, and seed 2 1.025, 2.2% and
# 1.067, 0.23%, but seed 1 1.072, 3.0% and 1.140, 0.27% (above the 1.10 bar; stage 2 with a
# training-only weight 300 instead: 1.11 at 1.4% after 1.5M steps, stopped); a shorter one
# (4M + 2.5M): stage 1 1.082, stage 2 1.114 after 1.5M (stopped). Trained on 2-D, each axis
# meets a range of start fractions, and PPO fits the gains along all of them; trained on 1-D it
# fits the one reach that every axis scales.
# Tried before: the MLP actor (12M steps, one stage, the first shipped policy): 1.74, 0.26%,
# success 95%; the MLP actor in two stages (8M + 3M): 1.14, 1.9%, success 29%; the gain actor
# with an 8M-step stage 1: 1.18, 0.12%, success 100%; the gain actor without the Fourier
# features, one stage, 12M: 2-D 2.95, 1-D 2.41 (the learned gains are nearly constant in time).
# 3-D with the first (MLP-actor) 2-D policy: from scratch, 10M steps (20 min) stalled at 1.8%
# error, success 6%; the 2-D policy alone got 0.38%, 88%; fine-tuning at lin_3e-4 undid it
# within 250k steps (2.2% error; 10% without the critic warm-up); 256 copies and batch 8000:
# 0.37%, 88%, 1.99 J* (213 s).
PointReach1D-v0-stage1:
  <<: *default
  env_id: MinJerk/PointReach1D-v0
  policy: agents.policies.AxisSharedPolicy
  policy_kwargs: &axes_policy "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-2.0, state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0)"
  n_timesteps: !!float 6e6
  train_env_kwargs:
    terminal_weight: 100.0

MinJerk/PointReach1D-v0: &axes
  <<: *default
  policy: agents.policies.AxisSharedPolicy
  policy_kwargs: *axes_policy
  init_from: models/PointReach1D-v0-stage1
  critic_warmup: !!float 5e5
  n_timesteps: !!float 3e6
  learning_rate: lin_1e-4

# 2-D and 3-D are the 1-D policy (since the third session of 2026-12-17). The axis-shared gain
# actor is one linear law per axis, and each axis of a 2-D or 3-D reach starts at rest at its
# own fraction f of the amplitude (sum of f^2 = 1): it moves as the 1-D reach scaled by f, its
# jerk cost is f^2 times the 1-D one, so the reach costs the 1-D jerk_ratio exactly. The shipped
# 1-D policy run unchanged (100 held-out episodes, seed 0): 2-D and 3-D 1.0399889 J*, 0.21% of A,
# success 100%, the 1-D figures to 7 digits. The stage fits only a critic to the new
# observation (critic_warmup above n_timesteps: the actor never learns), so the folder is a full
# run to fine-tune from. The 1-D policy costs 6M + 3M steps, against 12M + 3M for the 2-D
# recipe it replaces (gain actor without time scaling, stage 1 at weight 100, stage 2 at
# lin_1e-4: 2-D 1.0998, 0.018%, success 100%, seeds 1, 2: 1.088, 1.038) and 4M more for 3-D
# (from that 2-D policy, lin_5e-5, 256 copies: 1.097, 0.064%).
MinJerk/PointReach2D-v0: &from_1d
  <<: *axes
  init_from: models/PointReach1D-v0
  critic_warmup: !!float 1e6
  n_timesteps: !!float 5e5

MinJerk/PointReach3D-v0:
  <<: *from_1d

# The target-jump task trains in two stages from scratch, with the gain actor's gains divided by
# powers of the time to go (time_scaling=1.0: g_k / (tau + 1)^(n-k), the form of Hoff & Arbib's
# re-planning law; agents/policies.py). Stage 1: 8M steps, training-only terminal weight 300;
# stage 2 (since the fourth session of 2026-12-17): a fresh VecNormalize reward scale
# (init_statistics: false), 500k steps of critic warm-up, then the learning rate rises from 0
# over 500k steps (lr_warmup) to lin_1e-3, 3M steps in all, with a training-only terminal
# weight 10000 (the registered 1000's own optimum reaches only 86% success on the held-out
# episodes; 2000 and 3000 reach 100%). Seeds 0, 1 and 2, each from its own stage 1 (seeds 0
# and 1 trained on the machine of the third session of 2026-12-17, 2.0% and 1.8% of A off;
# seed 2 here, 0.87%), 100 held-out episodes: success 100%, 95% and 63%, error 0.19%, 0.19%
# and 0.77% of A, jerk cost 1.51x, 1.99x and 4.27x the feedback agent's.
# The reward scale copied from stage 1 (init_statistics true, the rest the same): 95%, 95%
# and 4%, 0.27%, 0.45%, 1.27%, 2.13x, 3.06x, 4.20x (shipped for an hour). Its running moments
# hold stage 1's 8M samples, so the scale follows the stiffer stage-2 returns only slowly.
# Seed 2's stage 1 has a heavy tail (12% of A off at the 90th percentile, 30% after the jumps
# at step 20); from it, with the copied scale, the periodic success swung between 0 and 79%;
# tried on it (copied scale): lin_5e-4: 0%; weight 3000: 81%; 256 copies with batch 8000: 0%
# periodic at 1.5M (stopped); clip_range 0.1: 25% periodic at 1M (stopped).
# With the copied scale (as in every try below): without the ramp the first actor update
# after the critic warm-up took an approximate KL of
# 7-9 (Adam's first steps move every parameter by about the learning rate), and the stage 2
# shipped until then (lin_3e-4, no ramp) gave 74% and 87% from the same two stage 1s. Tried
# on them: the ramp at lin_3e-4: 80% and 95% (seed 0 plateaued at 74-79% periodic from 1.25M
# steps); SB3's target_kl 0.02 at lin_3e-4 without the ramp: the first update still took a KL
# of 0.58 and the early stop also starves the critic (seed 0: 3.2% of A off, success 0; seed 1:
# 71-90% periodic, stopped); the ramp at lin_1e-3 with 2M steps in all: 81% (seed 0); a
# training-only jump_window (0.25, 0.4) at lin_3e-4 with the ramp: 79% (seed 0). A 6M-step stage 1 (for the
# budget) fell from 0.9% to 21% of A at 3.75M steps on seed 1 (stopped).
# The policy shipped before (stage 2 at lin_3e-4 without the ramp, from the stage 1 of
# 2026-12-16, seed 0, 100 held-out episodes, 2026-12-16, second session): success 95%, error
# 0.17% of A, jerk cost 2.04x the feedback agent's (stage 1: 2.1%, 1.63x), 1257 + 578 s. Its
# misses were the five jumps at the last step of the window (step 20 of 50: 3.3-3.6% of A
# off). Stage 2 from that stage 1, without the ramp: 2M steps at lin_3e-4, lin_4e-4 and
# lin_5e-4: 86%, 89%, 80%;
# weight 3000: 91%, 0.21%, 2.14x; at lin_1e-4: 88%, 0.71%, 1.70x (weight 10000: 88%,
# 0.73%, 1.70x); at lin_5e-4: 72%, 0.61%, 2.00x; training-only jump_window (0.1, 0.5): 47%;
# training-only jump_probability 0.5 (weight 3000, lin_3e-4): 70%, 0.80%, 1.74x.
# Before it (the policy shipped until then): stage 1 at weight 100, stage 2 at lin_1e-4:
# success 73%, error 0.95% of A, jerk cost 1.37x the feedback agent's (stage 1: 1.9%, 1.15x);
# its misses were the late jumps (0.3-0.4 D: success 33%), its late position gains 4-14x below
# the LQ optimum's.
# A warm start from the 2-D policy does not re-plan: the 2-D training meets only scaled copies
# of one reach, so the gain policy's response to the state after a jump is not pinned down
# (the unscaled gain 2-D policy shipped then, rescaled and run alone: 40% of A off); training on the jumps meets them.
# The gain actor without time_scaling (the policy shipped before, same two stages, registered
# weight in stage 2): success 6%, 1.25%, jerk 1.61x feedback (stage 1: 2.6%); its late
# position gains were 5-10x below the optimum's. time_scaling=0.3 blew up at lin_1e-3 (the
# factor reaches 30 at the end: commands saturate after the first update) and at lin_3e-4
# was at 8.5% error after 6M steps (stopped). A third stage from the shipped policy (lin_5e-5,
# weight 3000) drifted to 1.4-2.1% within 1.75M steps (stopped).
# Tried without time_scaling in stage 2 (2026-12-16, all worse, stopped): training-only
# terminal weight 10000; 256 copies with batch 8000; training-only jump_window (0.1, 0.6).
# Tried with the first (MLP-actor) 2-D policy: the rescaled policy fine-tuned at lin_5e-5 (6M
# steps): 19% error, success 0; the plain recipe (MlpPolicy, 12M steps): 58%; the MLP axis
# recipe from scratch: 49% after 6.75M steps; warm-started at lin_5e-4: 130% within 2.75M
# steps; at lin_2e-4 (8M steps): the return rose (-11400 -> -7500) while the error grew to 26%.
MinJerk/PointReach2D-TargetJump-v0:
  <<: *axes
  policy_kwargs: *axes_policy
  init_from: models/PointReach2D-TargetJump-v0-stage1
  init_statistics: false
  critic_warmup: !!float 5e5
  lr_warmup: !!float 5e5
  n_timesteps: !!float 3e6
  learning_rate: lin_1e-3
  train_env_kwargs:
    terminal_weight: 10000.0

PointReach2D-TargetJump-v0-stage1:
  <<: *default
  env_id: MinJerk/PointReach2D-TargetJump-v0
  policy: agents.policies.AxisSharedPolicy
  policy_kwargs: *axes_policy
  n_timesteps: !!float 8e6
  train_env_kwargs:
    terminal_weight: 300.0

# The perturbed task starts from the 1-D policy (since the third session of 2026-12-17; its
# commands rescaled to the task's action unit, action_scale 4 against 2: warm_start calls
# scale_actions), fits a critic for 500k steps, then fine-tunes at lin_2e-5 with 256 copies and
# batch 8000 (32000 steps per update) and a training-only terminal weight 3000, 1.5M steps in
# all (117 s). Seed 0 (100 held-out episodes): error 0.43% of A, success 93%, jerk cost 1.01x the
# feedback agent's. The 1-D policy unchanged already gets 0.45%, 90%, 1.01x (its misses are
# short reaches, 1.0-1.6% of A off: the fixed 1 N push is a larger part of a short movement).
# Over 300 episodes (held-out seeds 1000000 + j, the benchmark's 0 + j and 2000000 + j) every
# candidate lies near 90%: this recipe 91.3%, the 1-D policy unchanged 89.7%, the policy it
# replaces 90.7%.
# Fine-tunes from the 1-D policy tried (seed 0; held-out, then 300-episode success): lin_1e-4
# with 64 copies (1.5M steps): the periodic success fell from 91% to 65-72% at the first actor
# updates (stopped); lin_5e-5, 256 copies, weight 10000 (2.5M): 87-89% periodic (stopped);
# lin_3e-5, 256 copies, weight 3000, 2M: 91%, 92.7%, 1.02x (184 s); lin_2e-5, weight 10000: 92%,
# 91.3%, 1.01x (185 s). A fresh reward scale (init_statistics: false, fourth session of
# 2026-12-17): 89%, 1.01x; with it and lr_warmup 5e5 at lin_5e-5: 90%, 1.02x (not adopted).
# Replaced (shipped until then): two stages from scratch with the time-scaled gain actor (stage
# 1: 8M steps, training-only weight 100; stage 2: 3M at lin_1e-4 after 500k of critic warm-up,
# training-only weight 3000): error 0.27% of A, success 95%, jerk cost 1.09x the feedback
# agent's (stage 1: 2.3%, 1.03x), 1206 + 448 s.
# Before it (the policy shipped until 2026-12-16): the then-shipped gain 2-D policy (no time
# scaling), rescaled, fine-tuned with 256 copies, batch 8000, lin_5e-5, 6M steps after 1M of
# critic warm-up: 0.53%, success 80% (alone, rescaled: 0.58%, 83%). Tried on it (stopped,
# worse): training-only weight 10000 (81-85% periodic through 4.75M steps); a fine-tune on short
# reaches only (amplitude_range (0.05, 0.15)): 68% at lin_5e-5, 16% at lin_1e-4.
# With the first (MLP-actor) 2-D policy: from scratch (seed 0) it learned slowly (15% error
# after 4.75M steps, success 0); the rescaled 2-D policy alone got 0.94% error, success 52%;
# fine-tuned at lin_1e-4 it drifted to 2.1%, 9% (2.25M), at lin_5e-5 with 64 copies (8000
# steps per update) to 1.24%, 28% (6M); with 256 copies and batch 8000 (32000 steps per
# update, 4x fewer, less noisy updates) it kept 0.94%, 53%.
MinJerk/PointReach2D-Perturbed-v0:
  <<: *axes
  init_from: models/PointReach1D-v0
  critic_warmup: !!float 5e5
  n_timesteps: !!float 1.5e6
  learning_rate: lin_2e-5
  n_envs: 256
  batch_size: 8000
  train_env_kwargs:
    terminal_weight: 3000.0

# The cost-order experiment ("why not minimum snap?"): the 1-D task with the action and the
# scored cost moved to acceleration (n = 2) or snap (n = 4). n = 2 keeps the first, one-stage
# recipe (the default block: MlpPolicy, 12M steps, the registered weights); n = 4 trains the two
# stages of the jerk task (below).
PointReach1D-v0-order2:
  <<: *default
  env_id: MinJerk/PointReach1D-v0
  env_kwargs:
    cost_order: 2

# With snap as the action, exploration noise at log_std -2 costs ~20000 in the terminal term
# (jerk error (j D^3/A)^2): the one-stage MLP recipe kept the point still (91% error after 12M
# steps at log_std -2; 72% at -4, the policy shipped until the third session of 2026-12-16; the
# 2-D recipe's state-dependent noise: 100% after 4.25M; the unscaled gain actor: 200%
# (overshoot) after 3.5M; the time-scaled gain actor at lin_1e-3: 17x A off after the first
# update). Order 4 therefore trains the two stages of the jerk task with the time-scaled gain
# actor at smaller learning rates (10x in stage 1, about 3x in stage 2) and log_std -4: stage 1 6M steps at lin_1e-4 with the
# training-only weight 100 (the weight-100 optimum stops 1.0% short at order 4 too); stage 2 at
# lin_3e-5 on the registered weight. Seed 0 (100 held-out episodes): stage 1 1.5% of A off at
# 3.66x the minimum snap cost; stage 2 0.47%, success 100%, 3.58x, peak/mean speed 2.66
# (analytic 2.19); 1376 + 467 s (2026-12-16). Retrained on the machine of the third session of
# 2026-12-17 (the shipped policies since): stage 1 2.5% at 2.84x; stage 2 0.17%, success 100%,
# 2.79x, peak/mean 2.59; 742 + 337 s.
PointReach1D-v0-order4-stage1:
  <<: *default
  env_id: MinJerk/PointReach1D-v0
  env_kwargs:
    cost_order: 4
  policy: agents.policies.AxisSharedPolicy
  policy_kwargs: &order4_policy "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-4.0, state_dependent_std=True, actor='gain', time_features=16, time_scaling=1.0)"
  n_timesteps: !!float 6e6
  learning_rate: lin_1e-4
  train_env_kwargs:
    terminal_weight: 100.0

PointReach1D-v0-order4:
  <<: *default
  env_id: MinJerk/PointReach1D-v0
  env_kwargs:
    cost_order: 4
  policy: agents.policies.AxisSharedPolicy
  policy_kwargs: *order4_policy
  init_from: models/PointReach1D-v0-order4-stage1
  critic_warmup: !!float 5e5
  n_timesteps: !!float 3e6
  learning_rate: lin_3e-5

# The arm (MuJoCo, no native vector env: DummyVecEnv of gym.make copies). Its observation mixes
# joint angles, activations and hand state, so the MLP recipe normalises observations too.
# ArmReach-v0 in two stages, as the point mass: stage 1 on the registered terminal weight 100
# (5.5M steps), stage 2 from it with the training-only weight 1000 at lin_1e-4 (2.5M).
# Seed 0, 100 held-out episodes: stage 1 alone: jerk_ratio 1.24, 2.8 mm, success 86% (814 s);
# stage 2: 1.38, 0.58 mm, success 100% (384 s; two or three trainings at a time); seeds 1 and 2:
# 0.80 mm, 100%, 1.34 and 1.29 mm, 100%, 1.28 (3 seeds: jerk_ratio 1.335 +- 0.126). The registered weight
# reaches the 5 mm bar given 5.5M steps (it was judged at 1.6M before).
# One stage with weight 1000 for 8M steps (the policy shipped before): 1.9 mm, success 100%,
# jerk_ratio 2.48; seed 1 86%, 5.09 (100 held-out episodes). 5.5M steps: 71%, 2.30 and 71%, 7.61.
ArmReach-v0-stage1: &arm
  <<: *default
  env_id: MinJerk/ArmReach-v0
  n_timesteps: !!float 5.5e6
  n_envs: 16
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 128
  batch_size: 512
  learning_rate: lin_5e-4
  # SB3's state-independent noise. The state-dependent noise of the point mass
  # (agents.policies.StateStdMlpPolicy) was worse here: seed 0, 5.5M steps: 5.2 mm, success 20%
  # (20 fixed episodes), jerk_ratio 3.3, against 1.5 mm, 60%, 2.3.
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-3.0)"
  train_env_kwargs: {}

MinJerk/ArmReach-v0:
  <<: *arm
  init_from: models/ArmReach-v0-stage1
  critic_warmup: !!float 2e5
  n_timesteps: !!float 2.5e6
  learning_rate: lin_1e-4
  # Training-only reward weight (the task and its metrics stay the registered ones): the
  # registered 100 leaves the hand a few mm off; 1000 presses it to the 5 mm bar.
  train_env_kwargs:
    terminal_weight: 1000.0

# From scratch (the target-jump recipe until the third session of 2026-12-17; the stage-1 block
# stays, shipped as models/ArmReach-TargetJump-v0-stage1, as the from-scratch comparison): two
# stages, with the arm's gain actor (agents.policies.ArmGainPolicy,
# since the fifth session of 2026-12-16: command = G(posture, clock, A) [activations, hand
# errors] + b, the hand gains times A / 0.1 m and divided by (tau + 1)^(3-k); observations not
# normalised, since the gains act on them). Stage 1 (shipped as models/ArmReach-TargetJump-v0-
# stage1): 5M steps from scratch, training-only weight 1000. Seed 0 (100 held-out episodes):
# 2.2 mm, success 79%, jerk_ratio 12.7, jerk cost 2.87x the feedback agent's (2280 s, two
# trainings at a time); its misses are late jumps (jump at 0.15-0.2 s: success 58%; before
# 0.15 s: 96%). Stage 2 (since the first session of 2026-12-17): from it, 200k steps of critic
# warm-up, then 3M steps in all at lin_5e-5 with the training-only weight 10000: 1.2 mm,
# success 95%, jerk_ratio 19.1 (1260 s); seeds 1, 2 (each from its own stage 1): 90%, 92%. Tried for stage 2: 2M steps, weight 10000: 1.3 mm,
# 90%, 16.8; 2M, weight 3000: 2.0 mm, 87%, 12.8. The MLP recipe shipped before the gain actor
# (one stage, observations normalised): 33 mm, success 0, 6.85. The form holds the re-planning
# law: regressed on the feedback agent's commands it reaches the jumped targets (tests).
# Tried: time_scaling 0.1 (the feedback agent's gains grow about 500x over the movement): blew
# up (3x A off, jerk_ratio ~10^4 after 550k steps).
ArmReach-TargetJump-v0-stage1: &arm_gain
  <<: *arm
  env_id: MinJerk/ArmReach-TargetJump-v0
  n_timesteps: !!float 5e6
  policy: agents.policies.ArmGainPolicy
  normalize: "{'norm_obs': False, 'norm_reward': True}"
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-3.0, state_dependent_std=True, time_features=16, time_scaling=1.0)"
  train_env_kwargs:
    terminal_weight: 1000.0

# The target-jump arm since the third session of 2026-12-17: the gain actor is first cloned
# from a baseline agent (imitate: 200 episodes of its commands with noise 0.05, about 10k
# samples; about a minute): since the sixth session of 2026-12-17 `informed`, which hedges
# towards where the target is expected to jump (median jerk_ratio 3.46, the causal optimum),
# before that `feedback`. Seed 0 (100 held-out episodes) with the `informed` clone: jerk_ratio
# 5.29, 0.54 mm, success 100%, median return -6.49, 1.23x feedback, 400 s (the clone fits 94%
# of the command variance). The rest of this paragraph is the `feedback` clone's. Then PPO: 200k steps of critic warm-up (the actor frozen), a 200k-
# step ramp of the learning rate to lin_5e-5, 1M steps in all, training-only weight 1000 (the
# stage-1 block's), and a 7.4x smaller exploration noise (log_std_init -5: std 0.0067 of the
# action unit). Seed 0 (100 held-out episodes): jerk_ratio 5.75, 0.44 mm, success 100% (the
# clone alone: 4.39, 0.06 mm, 100%, but a mean return of -14.3 against PPO's -7.0: PPO trades
# jerk for the terminal velocity and acceleration errors that the clone leaves). With the
# stage-1 noise (log_std_init -3) the critic explained none of the return (explained variance
# about 0) and PPO undid the clone (jerk_ratio 4.8 -> 41 in 750k steps, stopped); with the
# small noise at lin_2e-4: 13.4 at 700k (stopped); with the registered weight 100: 5.79,
# 0.46 mm, 100%, return -7.8. The PPO recipe before it (from the stage-1 block from scratch,
# 5M + 3M steps, 3540 s): 19.1, 1.2 mm, 95%.
MinJerk/ArmReach-TargetJump-v0:
  <<: *arm_gain
  imitate: informed
  imitate_episodes: 200
  critic_warmup: !!float 2e5
  lr_warmup: !!float 2e5
  learning_rate: lin_5e-5
  n_timesteps: !!float 1e6
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-5.0, state_dependent_std=True, time_features=16, time_scaling=1.0)"

# The perturbed arm as the target-jump one, cloned from the `informed` agent (since the sixth
# session of 2026-12-17: feedback with a disturbance observer that also cancels the rest of a
# push once it has seen its start; median jerk_ratio 3.26). The gain actor cannot hold the
# push's phase, so the clone fits 78% of the command variance (min_jerk's: 97.5%), and PPO
# keeps part of the cancellation. Seed 0 (100 held-out episodes): jerk_ratio 7.82, 0.11 mm,
# success 100%, median return -7.45, 423 s. Cloned from `min_jerk` (shipped until then; its
# plan-tracking commands recovered from the pushes at less jerk than the feedback agent's
# re-planning had before the observer): 11.0, 0.23 mm, 100%, return -9.27, 520 s. The PPO recipe
# before that (from the target-jump stage 1, 5M + 2M steps at weight 3000, 3086 s): 14.3,
# 1.7 mm, 98%.
MinJerk/ArmReach-Perturbed-v0:
  <<: *arm_gain
  env_id: MinJerk/ArmReach-Perturbed-v0
  imitate: informed
  imitate_episodes: 200
  critic_warmup: !!float 2e5
  lr_warmup: !!float 2e5
  learning_rate: lin_5e-5
  n_timesteps: !!float 1e6
  policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh, log_std_init=-5.0, state_dependent_std=True, time_features=16, time_scaling=1.0)"
