algo: ppo
agent: generic_ppo
env_id: MinJerk/PointReach1D-v0
seed: 0
steps: 2400256
wall_s: 558.3
steps_per_s: 4299.2
command: python -m rl_zoo3.train --algo ppo --env MinJerk/PointReach1D-v0 --gym-packages
  envs --conf-file hyperparams/generic_ppo.yml -f /tmp/zoo/runs/ppo1d --seed 0 --eval-freq
  -1 --num-threads 1
