# The SLURM launcher's twin on this machine (submitit's local executor): the same job handling,
# tested here. python -m cep.evaluate -m sweep=table1 agent=planner hydra/launcher=local_cluster
defaults:
  - submitit_local

timeout_min: 120
cpus_per_task: 1
mem_gb: 4
nodes: 1
tasks_per_node: 1
