# @package _global_
# Minutes on a 2-core CPU.
train:
  total_frames: 2000
