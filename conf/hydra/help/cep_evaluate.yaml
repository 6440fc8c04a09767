# python -m cep.evaluate --help (Hydra's help, with cep's groups, main keys and examples). $$ is a literal dollar.
app_name: cep.evaluate
header: |
  python -m cep.evaluate [group=option ...] [key=value ...]
  Monte-Carlo evaluation of a trained run (model=<run folder or model.zip>) or of a motion planner alone
  (agent=planner planner=<name>) on a paired seed bank; writes evaluation.json and episodes.csv. Every value
  is honoured exactly or refused at start-up with one line "key=value: allowed range" and exit status 2.
footer: |
  Every key, its meaning and its range: cep/runs/config.py (EvaluateRun). The composed config: --cfg job.
  Hydra's own flags and groups (launchers, sweeps): --hydra-help.
template: |
  ${hydra.help.header}
  == Groups (group=option) ==
  $APP_CONFIG_GROUPS

  == Main keys (key=value) ==
  model=<run folder or model.zip>    the trained run; its env.* and agent settings come with it (others are refused)
  agent=iac|sr2l|planner             the run's agent (checked against the model), or planner: the planner alone
  arena=rect200|circle|...           the confinement to evaluate in; arena.<param>=... for its parameters
  pursuers=30                        number of pursuers, in [0, 1000]
  speed_ratio=1.5 sensing_ratio=1.5  V' and R', each > 0 (ratios=v1_r1 ... sets both: Table 1's rows)
  eval.episodes=200                  episodes, in [1, 1e7]
  eval.bank=tuning|test              the named seed bank (first seeds 1,000,000 and 7,000,000)
  eval.seed=1000000                  a bank of one's own instead: episode k starts from reset(seed=eval.seed + k)
  eval.policy=deployed|actor         an SR2L run with its scaffold, or its actor alone
  eval.batch=64                      episodes in lockstep, in [1, 1024]
  device=cpu                         cpu, or cuda / cuda:<N> / mps where torch sees that device

  == Examples ==
  python -m cep.evaluate agent=planner pursuers=50 ratios=v1_r1 eval.episodes=1000
  python -m cep.evaluate model=outputs/<date>/<time>_train_sr2l eval.policy=actor arena=star
  python -m cep.evaluate -m sweep=table1 agent=sr2l model=<run folder>

  ${hydra.help.footer}
