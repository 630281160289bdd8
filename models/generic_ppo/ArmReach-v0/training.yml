algo: ppo
agent: generic_ppo
env_id: MinJerk/ArmReach-v0
seed: 0
steps: 2400256
wall_s: 801.5
steps_per_s: 2994.7
command: python -m rl_zoo3.train --algo ppo --env MinJerk/ArmReach-v0 --gym-packages
  envs --conf-file hyperparams/generic_ppo.yml -f runs/zoo --seed 0 --eval-freq -1
  --num-threads 1
