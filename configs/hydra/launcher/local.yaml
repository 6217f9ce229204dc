# Local parallel runs of a sweep: joblib (hydra-joblib-launcher, installed with phalanx).
#   phalanx train -m hydra/launcher=local algo=mapf_dqn,centralized,maddpg seed=0,1,2
# n_jobs sweep jobs run at once, each its own process with one torch thread (threads=null in a
# multirun), so n_jobs = the cores to keep busy. `hydra/launcher=joblib` is the plugin's own
# preset (n_jobs=-1: every core). Fields: https://hydra.cc/docs/plugins/joblib_launcher/
defaults:
  - joblib

n_jobs: 2
prefer: processes
verbose: 0
