# @package _global_
# Minutes on a 2-core CPU. Env sizes and budgets: experiment_env/quick_<env>.yaml;
# learner settings: experiment_algo/quick_<algo>.yaml.
collector:
  num_envs: 8
  frames_per_batch: null
train:
  total_frames: 200000
  checkpoint_every: 10
eval:
  every: 10
  episodes: 8
  final_episodes: 32
