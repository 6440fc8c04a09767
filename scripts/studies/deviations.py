"""cep's deviations from the paper (docs/deviations.md), each re-measured one value apart on the tuning bank: SR2L
trained with the package defaults against SR2L trained with the paper's value of that one key, on the same training
seeds, both played (deployed and the actor alone) on the same tuning-bank episodes of the default cell and the five
cells V' = R' = 1, where the differences show; the planner's gains with PFM alone. Writes results/deviations/.

    python scripts/studies/deviations.py --seeds 0 1 2           # hours on 2 cores; resumable, also on a fresh clone
    python scripts/studies/deviations.py --rows 5 7 --seeds 0    # some rows, one seed
    python scripts/studies/deviations.py --rows 2 --seeds 0 --episodes 20 --train-override train.episodes=5 \\
        --work outputs/deviations_try --out outputs/deviations_try/report                       # a few minutes

Each finished (row, seed) joins ``<out>/deviations.json`` at once and is never played again: the study continues
from the file committed under results/, whatever machine or session ran the rest. The default runs are the
reproduction's (``--reuse``: its runs/sr2l_seed<s>, trained by the same command) where they exist.
"""

from __future__ import annotations

import json
from pathlib import Path

from cep.analysis.report import add_paired, markdown_table
from cep.analysis.studies import cell_name, mean_escape, rows_of, verdicts_against
from cep.runs.records import write_json
from cep.runs.studies import CELLS, Plan, run_study, study_arguments

ROOT = Path(__file__).resolve().parents[2]  # the repository: the studies run from it and write under it

#: docs/deviations.md's rows: number -> (what, the overrides that restore the paper, agent: sr2l trains, planner
#: plays alone)
DEVIATIONS = {
    1: ("what SR2L stores when the planner acts", ["experiment=ablation/store_executed"], "sr2l"),
    2: ("SR2L's comparator", ["agent.scaffold.lookahead=1"], "sr2l"),
    3: ("the actor's observation", ["env.observation=state"], "sr2l"),
    4: ("distilling the scaffold into the actor", ["experiment=ablation/no_imitation"], "sr2l"),
    5: ("SAC's nets", ["experiment=ablation/small_nets"], "sr2l"),
    6: ("beta", ["experiment=ablation/beta10"], "sr2l"),
    7: ("the planner's gains", ["planner=pfm_kb1"], "planner"),
}
POLICIES = ("deployed", "actor")
BANK = "tuning"


def default_run(args, seed: int) -> Path:
    found = args.reuse / "runs" / f"sr2l_seed{seed}" if args.reuse else None
    return found if found and (found / "metrics.json").is_file() else args.work / "runs" / f"default_seed{seed}"


def measured(args) -> dict:
    """The finished records of ``<out>/deviations.json`` by (row, seed)."""
    path = args.out / "deviations.json"
    return {(r["row"], r["seed"]): r for r in json.loads(path.read_text())} if path.is_file() else {}


def seeds_of(args, row: int) -> list[int | None]:
    return [None] if DEVIATIONS[row][2] == "planner" else args.seeds


def plan(args) -> Plan:
    steps, done = Plan(), measured(args)
    for row in args.rows:
        _, overrides, agent = DEVIATIONS[row]
        for seed in seeds_of(args, row):
            if (row, seed) in done:  # measured already (here or on another machine)
                continue
            if agent == "planner":
                for label, chosen in (("default", ["planner=pfm"]), ("paper", overrides)):
                    steps.evaluate(f"row{row}_{label}", ["agent=planner", *chosen], args.work / "eval" / f"row{row}"
                                   / label, args.episodes, bank=BANK)
                continue
            runs = {"default": default_run(args, seed), "paper": args.work / "runs" / f"row{row}_seed{seed}"}
            for label, folder in runs.items():
                name = f"train_{label}_seed{seed}" if label == "default" else f"train_row{row}_seed{seed}"
                after = steps.train(name, folder, [f"seed={seed}", *(overrides if label == "paper" else []),
                                                   *args.train_override], bank=BANK)
                where = args.work / "eval" / (f"default_seed{seed}" if label == "default" else f"row{row}_seed{seed}")
                for policy in POLICIES:
                    steps.evaluate(f"{where.name}_{policy}", ["agent=sr2l", f"model={folder}", f"eval.policy={policy}"],
                                   where / policy, args.episodes, after, bank=BANK)
    # a default run and its evaluations serve every row of its seed: each listed once
    steps.trainings = list({s.name: s for s in steps.trainings}.values())
    steps.evaluations = list({s.name: s for s in steps.evaluations}.values())
    return steps


def compared(default_folder: Path, paper_folder: Path) -> dict | None:
    """The default against the paper's value on the same episodes, cell by cell; None until both are complete."""
    rows = rows_of(default_folder, "default") + rows_of(paper_folder, "paper")
    if mean_escape([r for r in rows if r["agent"] == "default"]) is None or \
            mean_escape([r for r in rows if r["agent"] == "paper"]) is None:
        return None
    add_paired(rows, "paper")  # "above": the default strictly above the paper's value
    default = [r for r in rows if r["agent"] == "default"]
    paper = {cell_name(r): r for r in rows if r["agent"] == "paper"}
    return {"default_mean_escape_pct": mean_escape(default),
            "paper_mean_escape_pct": mean_escape(list(paper.values())),
            "default_vs_paper": verdicts_against(default, "paper"),
            "cells": {cell_name(r): {"default_escape_pct": r["escape_pct"],
                                     "paper_escape_pct": paper[cell_name(r)]["escape_pct"],
                                     "only_default": r["only_ours"], "only_paper": r["only_paper"],
                                     "p": r["p_vs_paper"], "verdict": r["vs_paper"]} for r in default}}


def record(args) -> list[dict]:
    """Every finished record: those of ``<out>/deviations.json`` and each (row, seed) whose evaluations are now
    complete in the work folder, written there at once."""
    args.out.mkdir(parents=True, exist_ok=True)
    done = measured(args)
    for row in args.rows:
        what, overrides, agent = DEVIATIONS[row]
        for seed in seeds_of(args, row):
            if (row, seed) in done:
                continue
            if agent == "planner":
                found = {"pfm": compared(args.work / "eval" / f"row{row}" / "default",
                                         args.work / "eval" / f"row{row}" / "paper")}
            else:
                found = {policy: compared(args.work / "eval" / f"default_seed{seed}" / policy,
                                          args.work / "eval" / f"row{row}_seed{seed}" / policy) for policy in POLICIES}
            if all(found.values()):
                done[row, seed] = {"row": row, "what": what, "paper": overrides, "seed": seed, "bank": BANK,
                                   "episodes": args.episodes,
                                   "cells": [cell_name({"speed_ratio": v, "sensing_ratio": r, "pursuers": m})
                                             for v, r, m in CELLS], "policies": found}
                write_json(sorted(done.values(), key=lambda r: (r["row"], -1 if r["seed"] is None else r["seed"])),
                           args.out / "deviations.json")
    return list(done.values())


def report(args) -> None:
    records = record(args)
    table = []
    for number in DEVIATIONS:
        mine = sorted((r for r in records if r["row"] == number), key=lambda r: -1 if r["seed"] is None else r["seed"])
        if not mine:
            continue
        for policy in mine[0]["policies"]:
            found = [r["policies"][policy] for r in mine]
            counts = [f"{f['default_vs_paper']['above']}-{f['default_vs_paper']['tied']}-"
                      f"{f['default_vs_paper']['below']}" for f in found]
            table.append([number, DEVIATIONS[number][0], f"`{' '.join(DEVIATIONS[number][1])}`", policy,
                          " / ".join("-" if r["seed"] is None else str(r["seed"]) for r in mine),
                          " / ".join(f"{f['default_mean_escape_pct']:g}" for f in found),
                          " / ".join(f"{f['paper_mean_escape_pct']:g}" for f in found), " / ".join(counts)])
    lines = ["# cep's deviations from the paper, re-measured one value apart", "",
             f"SR2L with the package defaults against SR2L trained with the paper's value of one key (PFM alone for "
             f"the planner's gains), on the same training seeds; escape % averaged over the default cell and the "
             f"five V' = R' = 1 cells of the {BANK} bank ({args.episodes} paired episodes a cell); the default's "
             "cells strictly above / tied / strictly below the paper's value (McNemar's exact test, p < 0.05).", "",
             *markdown_table(["row", "what", "the paper's value", "policy", "seeds", "default, % per seed",
                              "paper's value, % per seed", "default vs paper's value, cells per seed"], table)]
    (args.out / "deviations.md").write_text("\n".join(lines) + "\n")


def argument_parser():
    parser = study_arguments(__doc__, ROOT, "deviations", "deviations",
                             "the reproduction's work folder: its default SR2L runs (runs/sr2l_seed<s>)")
    parser.add_argument("--rows", type=int, nargs="+", default=list(DEVIATIONS), choices=list(DEVIATIONS),
                        help="the rows of docs/deviations.md to measure")
    return parser


def main(argv=None) -> None:
    run_study(argument_parser().parse_args(argv), ROOT, plan, report, "deviations.md")


if __name__ == "__main__":
    main()
