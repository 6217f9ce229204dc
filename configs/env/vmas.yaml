defaults:
  - vmas_config
  - _self_

scenario: navigation
n_agents: 4
max_steps: 100
extra: {}
