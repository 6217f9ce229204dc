# @package _global_
# The chapter-3 joint network ("POMDP" baseline of table 4.2) with chapter-4 settings.
defaults:
  - thesis_ch4_ctdt
  - _self_
