# python -m cep.train --help (Hydra's help, with cep's groups, main keys and examples). $$ is a literal dollar.
app_name: cep.train
header: |
  python -m cep.train [group=option ...] [key=value ...]
  Train IAC (SB3 SAC) or SR2L on the confinement escape game, or evaluate a motion planner alone, in one
  run folder (outputs/<date>/<time>_train_<agent>/). Every value is honoured exactly or refused at
  start-up with one line "key=value: allowed range" and exit status 2.
footer: |
  Every key, its meaning and its range: cep/runs/config.py (TrainRun). The composed config: --cfg job.
  Hydra's own flags and groups (launchers, sweeps): --hydra-help.
template: |
  ${hydra.help.header}
  == Groups (group=option) ==
  $APP_CONFIG_GROUPS

  == Main keys (key=value) ==
  agent=iac|sr2l|planner             who learns: SAC alone, SAC with the scaffold, or the planner alone (no training)
  planner=pfm|pfm_kb1|straight|...   SR2L's scaffold and agent=planner's policy (conf/planner/)
  arena=rect200|circle|...           the confinement; arena.<param>=... for its size, centre, vertices, path
  pursuers=30                        number of pursuers, in [0, 1000]
  speed_ratio=1.5 sensing_ratio=1.5  V' = Ve_max / Vp_max and R' = R_e / R_p, each > 0 (ratios=v1_r1 sets both)
  seed=0                             in [0, 4294967295]
  device=cpu                         cpu, or cuda / cuda:<N> / mps where torch sees that device
  train.episodes=100                 training budget in episodes, in [1, 1e7]
  train.checkpoint_every=25          episodes between checkpoints (0: only at the end)
  train.eval_every=0                 episodes between evaluations of the actor alone (evals.csv)
  train.cells=default                the run's own env | table1: a Table 1 cell per episode | table1_v1: its V' = 1 cells
  train.select_every=0               episodes between validations of the actor alone; the best becomes model.zip (0: the last)
  eval.episodes=200 eval.seed=1000000  the final evaluation on the paired seed bank eval.seed + k
  env.n_rays=72 env.t_max=300 env.dt=0.1  LIDAR rays in [1, 3600], steps per episode, seconds per step
  agent.sac.buffer_size=100000       replay buffer (must fit in half the machine's memory); batch_size <= it
  agent.sac.net_arch=[256,256]       hidden widths in [1, 4096], at most 8 layers
  env.observation=channels           channels: D_l, D_b and t_f side by side | state: the paper's Eq. (state)
  agent.scaffold.beta=0              SR2L: the planner acts when D_f < -beta, beta in [0, 100]
  agent.scaffold.lookahead=2         SR2L: the comparator's horizon in steps, in [1, 100] (1: the paper's)
  agent.scaffold.imitate=1           SR2L: weight of the actor's copy of the planner's take-overs (0: off)
  agent.scaffold.dagger=0            SR2L: fraction of training steps the actor acts where the planner would, in [0, 1]
  agent.scaffold.imitate_on=takeovers  SR2L: what the actor copies: takeovers | every_step (the comparator's choice)
  agent.planner.k_b=10               the planner's pull to the boundary (k_p=1: its push from each pursuer), >= 0
  resume=<run folder>                continue a run from its newest complete checkpoint (only train.episodes may change)

  == Examples ==
  python -m cep.train debug=smoke                                   # a whole run in ~10 s
  python -m cep.train experiment=paper/algorithm1                              # SR2L as the paper writes Algorithm 1
  python -m cep.train agent=iac arena=circle pursuers=50 ratios=v1_r2 train.episodes=1000
  python -m cep.train -m hydra/launcher=joblib seed=0,1,2 agent=iac,sr2l experiment=study/convergence

  ${hydra.help.footer}
