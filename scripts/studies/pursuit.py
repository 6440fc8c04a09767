"""A harder benchmark: evaders against every pursuit strategy of conf/pursuit/ and against pursuers that learned;
writes results/pursuers/.

    python scripts/studies/pursuit.py                      # hours on 2 cores, resumable
    python scripts/studies/pursuit.py --strategy-seeds 0 1 2   # the evaders trained against each strategy on 3 seeds
    python scripts/studies/pursuit.py --seeds 0 --strategies intercept --episodes 20 --train-override \\
        train.episodes=10 --pursuer-override learn.timesteps=2000 --work outputs/pursuit_try --out outputs/pursuit_try

The evaders: PFM alone; SR2L deployed, its actor alone and IAC trained on the paper's pursuers (the reproduction's
runs, ``--seeds``); and SR2L and IAC trained against each other strategy (``pursuit=<name>``, seeds
``--strategy-seeds``, by default the first of ``--seeds``). The learned pursuers: ``python -m cep.train_pursuers``
(one PPO policy shared by every pursuer, trained against PFM in the default cell). Every evader plays every strategy
on the same test-bank episodes of the default cell and the five V' = R' = 1 cells (1000 a cell), and is paired with
PFM against the same strategy (McNemar).
"""

from __future__ import annotations

import json
from pathlib import Path

from cep.analysis.report import add_paired, markdown_table
from cep.analysis.studies import cell_name, mean_escape, rows_of, verdicts_against
from cep.runs.groups import group_options
from cep.runs.records import portable
from cep.runs.scheduler import Step, command
from cep.runs.studies import CELLS, Plan, cell_folder, evaluated, run_study, study_arguments

ROOT = Path(__file__).resolve().parents[2]  # the repository: the studies run from it and write under it

STRATEGIES = group_options("pursuit")  # the config group is the registry
REPRODUCTION = {"sr2l": "sr2l", "sr2l_actor": "sr2l_actor", "iac": "iac"}  # evader -> its Table 1 sweep folder


def pursuit_overrides(args, strategy: str) -> list[str]:
    return [f"pursuit={strategy}", *([f"pursuit.model={args.work / 'pursuers'}"] if strategy == "learned" else [])]


def strategy_seeds(args) -> list[int]:
    """The training seeds of the evaders trained against another strategy: ``--strategy-seeds``, else the first of
    ``--seeds`` (with every strategy, each seed is 8 more trainings and 360 more cells to evaluate)."""
    return args.strategy_seeds if args.strategy_seeds else args.seeds[:1]


def evaders(args) -> list[dict]:
    """Each evader: its label, what it was trained against, seed, the overrides that choose it, the run it needs."""
    found = [{"label": "pfm", "trained_against": "-", "seed": None, "chosen": ["agent=planner"], "run": None}]
    for trained_against in ["paper", *[s for s in args.strategies if s != "paper"]]:
        seeds = args.seeds if trained_against == "paper" else strategy_seeds(args)
        for seed in seeds:
            for agent in ("sr2l", "iac"):
                run_dir = (args.reuse / "runs" / f"{agent}_seed{seed}" if trained_against == "paper" and args.reuse
                           else args.work / "runs" / f"{agent}_{trained_against}_seed{seed}")
                for policy in (("deployed", "actor") if agent == "sr2l" else ("deployed",)):
                    label = agent if policy == "deployed" else f"{agent}_actor"
                    found.append({"label": label, "trained_against": trained_against, "seed": seed, "run": run_dir,
                                  "agent": agent, "chosen": [f"agent={agent}", f"model={run_dir}",
                                                             f"eval.policy={policy}"]})
    return found


def eval_folder(args, evader: dict, strategy: str) -> Path:
    """Where the evader's cells against ``strategy`` are: the reproduction's own sweep where it holds them with the
    study's episode count (pairs need the same episodes), else the study's folder."""
    if strategy == "paper" and evader["trained_against"] in ("paper", "-") and args.reuse:
        sweep = args.reuse / "table1" / REPRODUCTION.get(evader["label"], "pfm") / (
            "" if evader["seed"] is None else f"seed{evader['seed']}")
        if all(evaluated(sweep / cell_folder(cell) / "evaluation.json", args.episodes) for cell in CELLS):
            return sweep
    seed = "" if evader["seed"] is None else f"_seed{evader['seed']}"
    return args.work / "evaluations" / strategy / f"{evader['label']}_{evader['trained_against']}{seed}"


def plan(args) -> Plan:
    work = Plan()
    pursuers = args.work / "pursuers"
    learned = ()
    if "learned" in args.strategies and not (pursuers / "metrics.json").is_file():
        work.trainings.append(Step("train_pursuers", command("cep.train_pursuers", *args.pursuer_override,
                                                             f"hydra.run.dir={pursuers}")))
        learned = ("train_pursuers",)
    trained = {}
    for evader in evaders(args):
        if evader["run"] is None or evader["trained_against"] == "paper" and args.reuse:
            continue
        if evader["run"] not in trained:
            against = evader["trained_against"]
            trained[evader["run"]] = work.train(f"train_{evader['agent']}_{against}_{evader['seed']}", evader["run"],
                                                [f"agent={evader['agent']}", f"seed={evader['seed']}",
                                                 *pursuit_overrides(args, against), *args.train_override],
                                                learned if against == "learned" else ())
    for evader in evaders(args):
        needs = trained.get(evader["run"], ())
        for strategy in ["paper", *[s for s in args.strategies if s != "paper"]]:
            folder = eval_folder(args, evader, strategy)
            if args.reuse and args.reuse in folder.parents:
                continue  # the reproduction's own sweep: read, never written here
            work.evaluate(f"eval_{evader['label']}_{evader['trained_against']}_{evader['seed']}_{strategy}",
                          [*evader["chosen"], *pursuit_overrides(args, strategy)], folder, args.episodes,
                          needs + (learned if strategy == "learned" else ()))
    return work


def report(args) -> dict:
    strategies = ["paper", *[s for s in args.strategies if s != "paper"]]
    pfm = next(e for e in evaders(args) if e["label"] == "pfm")
    summary, table = {"strategies": strategies, "episodes": args.episodes, "evaders": []}, []
    baseline = {s: [{**r, "agent": "pfm"} for r in rows_of(eval_folder(args, pfm, s), "pfm")] for s in strategies}
    groups: dict[tuple, list[dict]] = {}
    for evader in evaders(args):
        groups.setdefault((evader["label"], evader["trained_against"]), []).append(evader)
    for (label, trained_against), members in groups.items():
        entry = {"evader": label, "trained_against": trained_against, "seeds": [e["seed"] for e in members]}
        cells = []
        for strategy in strategies:
            escapes, counts, worst = [], {"above": 0, "tied": 0, "below": 0}, None
            for evader in members:
                rows = rows_of(eval_folder(args, evader, strategy), label, evader["seed"])
                if label != "pfm":
                    rows = add_paired([*baseline[strategy], *rows], "pfm")[len(baseline[strategy]):]
                    counts = {k: counts[k] + v for k, v in verdicts_against(rows, "pfm").items()}
                escapes.append(mean_escape(rows))
                scored = [r for r in rows if "escape_pct" in r]
                if scored:
                    low = min(scored, key=lambda r: r["escape_pct"])
                    worst = (cell_name(low), low["escape_pct"]) if worst is None or low["escape_pct"] < worst[1] \
                        else worst
            found = [e for e in escapes if e is not None]
            mean = round(sum(found) / len(found), 1) if found else None
            entry[strategy] = {"escape": escapes, "mean": mean, "vs_pfm": counts if label != "pfm" else None,
                               "worst_cell": worst}
            versus = "" if label == "pfm" else f" ({counts['above']}-{counts['tied']}-{counts['below']})"
            cells.append("-" if mean is None else f"{mean:g}{versus}")
        summary["evaders"].append(entry)
        table.append([label, trained_against, len(members), *cells])
    lines = ["# Evaders against each pursuit strategy", "",
             f"Escape % averaged over the default cell and the five V' = R' = 1 cells ({args.episodes} test-bank "
             "episodes a cell), mean over the training seeds; in brackets, against PFM playing the same strategy on "
             "the same episodes: cells strictly above / tied / strictly below (McNemar's exact test, p < 0.05), "
             "summed over seeds. *Trained against*: the pursuers the evader learned against.", "",
             *markdown_table(["evader", "trained against", "seeds", *strategies], table)]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "pursuit.md").write_text("\n".join(lines) + "\n")
    (args.out / "pursuit.json").write_text(json.dumps(summary, indent=2) + "\n")
    record = args.work / "pursuers" / "metrics.json"
    if "learned" in strategies and record.is_file():  # the learned pursuers' training and evaluation record
        (args.out / "learned_pursuers.json").write_text(json.dumps(portable(json.loads(record.read_text()), ROOT),
                                                                   indent=2) + "\n")
    return summary


def main(argv=None) -> None:
    parser = study_arguments(__doc__, ROOT, "pursuit", "pursuers",
                             "the reproduction's work folder: its SR2L and IAC runs and their Table 1 sweeps")
    parser.add_argument("--strategies", nargs="+", default=STRATEGIES, choices=STRATEGIES)
    parser.add_argument("--strategy-seeds", type=int, nargs="+", default=None,
                        help="training seeds of the evaders trained against another strategy (default: the first of "
                             "--seeds)")
    parser.add_argument("--pursuer-override", nargs="*", default=[], metavar="KEY=VALUE",
                        help="overrides for cep.train_pursuers, e.g. learn.timesteps=2000")
    run_study(parser.parse_args(argv), ROOT, plan, report, "pursuit.md")

if __name__ == "__main__":
    main()
