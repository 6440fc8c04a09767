# SLURM through submitit: python -m cep.train -m hydra/launcher=slurm hydra.launcher.partition=<yours> ...
# Every job is one run (or one Table 1 cell); resubmitting the same sweep is safe: a finished cell
# (evaluation.json / metrics.json present) is skipped and an interrupted training resumes from its
# checkpoint, as long as hydra.sweep.dir is fixed (the experiment configs fix it).
defaults:
  - submitit_slurm

timeout_min: 120
cpus_per_task: 1
mem_gb: 4
tasks_per_node: 1
nodes: 1
partition: null
array_parallelism: 64
# a job that reaches its time limit gets USR2 signal_delay_s before it, checkpoints and is requeued (at most this
# many times), resuming from the checkpoint; a preempted one is requeued however often
max_num_timeout: 3
setup:
  - export OMP_NUM_THREADS=1
