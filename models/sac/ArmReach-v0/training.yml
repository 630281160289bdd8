algo: sac
agent: sac
env_id: MinJerk/ArmReach-v0
seed: 0
steps: 140000
wall_s: 631.5
steps_per_s: 221.7
command: python -m rl_zoo3.train --algo sac --env MinJerk/ArmReach-v0 --gym-packages
  envs --conf-file hyperparams/sac.yml -f runs/zoo --seed 0 --eval-freq -1 --num-threads
  1
