algo: ppo
agent: generic_ppo
env_id: MinJerk/PointReach2D-v0
seed: 0
steps: 2400256
wall_s: 602.9
steps_per_s: 3981.2
command: python -m rl_zoo3.train --algo ppo --env MinJerk/PointReach2D-v0 --gym-packages
  envs --conf-file hyperparams/generic_ppo.yml -f runs/zoo --seed 0 --eval-freq -1
  --num-threads 1
