# Battle bot: face, shoot, chase, explore (trains nothing).
defaults:
  - scripted_config
  - _self_
