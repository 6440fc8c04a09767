"""The paper's claim that SR2L "is independent of the efficiency of the motion planner used", measured: SR2L
scaffolded by planners of clearly different quality, beside each planner alone and IAC; writes results/planners/.

    python scripts/studies/planners.py --seeds 0 1 2          # ~1 h on 2 cores, resumable
    python scripts/studies/planners.py --seeds 0 --planners straight --episodes 20 --train-override train.episodes=10 \\
        --work outputs/planners_try --out outputs/planners_try/report           # a few minutes

For each planner of conf/planner/ (pfm, pfm_kb1, straight, search, noisy with p = 0.3): the planner alone; SR2L
trained on it with the package defaults and with ``experiment=paper/algorithm1`` (Algorithm 1 as written), each run
deployed and its actor alone. Every policy plays the same test-bank episodes (1000 a cell) in the default cell and the
five cells V' = R' = 1; SR2L deployed is compared with its own planner alone on the same episodes (McNemar). Fig. 5's
metric, the episode at which the training reward per step reaches its plateau, beside IAC's. The package-default
runs on pfm and IAC are the reproduction's (``--reuse``), trained by the same commands.
"""

from __future__ import annotations

import json
from pathlib import Path

from cep.analysis.report import add_paired, markdown_table
from cep.analysis.studies import cell_name, mean_escape, per_seed, plateau, rows_of, verdicts_against
from cep.runs.groups import group_options
from cep.runs.studies import CELLS, Plan, run_study, study_arguments

ROOT = Path(__file__).resolve().parents[2]  # the repository: the studies run from it and write under it

#: every planner of conf/planner/ that can scaffold (the oracle plans on the true simulator: agent=planner only), the
#: default first
PLANNERS = sorted((p for p in group_options("planner") if p != "oracle"), key=lambda p: (p != "pfm", p))
SETTINGS = {"defaults": [], "algorithm1": ["experiment=paper/algorithm1"]}
POLICIES = ("deployed", "actor")


def reused(args, planner: str, setting: str) -> bool:
    """The package-default SR2L on pfm is the reproduction's: its runs and its Table 1 sweeps (the same cells)."""
    return (planner, setting) == ("pfm", "defaults") and args.reuse is not None


def run_folder(args, planner: str, setting: str, seed: int) -> Path:
    if reused(args, planner, setting):
        return args.reuse / "runs" / f"sr2l_seed{seed}"
    return args.work / "runs" / f"{planner}_{setting}_seed{seed}"


def eval_folder(args, planner: str, setting: str, policy: str, seed: int) -> Path:
    if reused(args, planner, setting):
        return args.reuse / "table1" / ("sr2l" if policy == "deployed" else "sr2l_actor") / f"seed{seed}"
    return args.work / "sr2l" / f"{planner}_{setting}_{policy}" / f"seed{seed}"


def plan(args) -> Plan:
    work = Plan()
    for planner in args.planners:
        work.evaluate(f"alone_{planner}", ["agent=planner", f"planner={planner}"], args.work / "alone" / planner,
                      args.episodes)
        for setting, overrides in SETTINGS.items():
            if setting not in args.settings or reused(args, planner, setting):
                continue
            for seed in args.seeds:
                folder = run_folder(args, planner, setting, seed)
                after = work.train(f"train_{planner}_{setting}_{seed}", folder,
                                   ["agent=sr2l", f"planner={planner}", *overrides, f"seed={seed}",
                                    *args.train_override])
                for policy in POLICIES:
                    work.evaluate(f"eval_{planner}_{setting}_{policy}_{seed}",
                                  ["agent=sr2l", f"model={folder}", f"eval.policy={policy}"],
                                  eval_folder(args, planner, setting, policy, seed), args.episodes, after)
    return work


def report(args) -> dict:
    summary, table = {"cells": [list(c) for c in CELLS], "episodes": args.episodes, "seeds": args.seeds,
                      "planners": {}}, []
    for planner in args.planners:
        alone = [{**r, "agent": "alone"} for r in rows_of(args.work / "alone" / planner, "alone")]
        entry = {"alone": mean_escape(alone), "alone_cells": {cell_name(r): r.get("escape_pct") for r in alone}}
        for setting in SETTINGS:
            for policy in POLICIES:
                escapes, verdicts, margins = [], [], []
                for seed in args.seeds:
                    mine = add_paired([*alone, *rows_of(eval_folder(args, planner, setting, policy, seed), "sr2l",
                                                        seed)], "alone")[len(alone):]
                    escapes.append(mean_escape(mine))
                    verdicts.append(verdicts_against(mine, "alone"))
                    margins.append(None if escapes[-1] is None or entry["alone"] is None
                                   else round(escapes[-1] - entry["alone"], 2))
                entry[f"{setting}_{policy}"] = {"escape": escapes, "margin": margins, "vs_alone": verdicts}
            entry[f"{setting}_plateau"] = [plateau(run_folder(args, planner, setting, s)) for s in args.seeds]
        summary["planners"][planner] = entry
        for setting in SETTINGS:
            deployed, actor = entry[f"{setting}_deployed"], entry[f"{setting}_actor"]
            table.append([planner if setting == "defaults" else "", setting, entry["alone"] if setting == "defaults"
                          else "", per_seed(deployed["escape"]), per_seed(deployed["margin"]),
                          _wins(deployed["vs_alone"]), per_seed(actor["escape"]), _wins(actor["vs_alone"]),
                          per_seed(entry[f"{setting}_plateau"])])
    if args.reuse:
        iac = [rows_of(args.reuse / "table1" / "iac" / f"seed{s}", "iac", s) for s in args.seeds]
        summary["iac"] = {"escape": [mean_escape(rows) for rows in iac],
                          "plateau": [plateau(args.reuse / "runs" / f"iac_seed{s}") for s in args.seeds]}
        table.append(["IAC (no planner)", "defaults", "-", "-", "-", "-", per_seed(summary["iac"]["escape"]), "-",
                      per_seed(summary["iac"]["plateau"])])
    lines = ["# SR2L with planners of different quality", "",
             f"Escape % averaged over the default cell and the five V' = R' = 1 cells ({args.episodes} test-bank "
             f"episodes a cell; one value per training seed, seeds {', '.join(map(str, args.seeds))}). *Margin*: "
             "SR2L deployed minus its planner alone. *Cells vs alone*: of the six cells, those strictly above / tied "
             "/ strictly below the planner alone on the same episodes (McNemar's exact test, p < 0.05), per seed. "
             "*Plateau*: the training episode at which the reward per step reaches its plateau (Fig. 5's metric). "
             "*algorithm1*: `experiment=paper/algorithm1`, Algorithm 1 as written.", "",
             *markdown_table(["planner", "SR2L setting", "alone", "SR2L deployed", "margin", "cells vs alone",
                              "its actor alone", "actor cells vs alone", "plateau episode"], table)]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "planners.md").write_text("\n".join(lines) + "\n")
    (args.out / "planners.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _wins(verdicts: list[dict]) -> str:
    """above-tied-below per seed; "-" for a seed not evaluated (no cell paired)."""
    return " / ".join(f"{v['above']}-{v['tied']}-{v['below']}" if sum(v.values()) else "-" for v in verdicts)


def main(argv=None) -> None:
    parser = study_arguments(__doc__, ROOT, "planners", "planners",
                             "the reproduction's work folder: its SR2L (pfm) and IAC runs and sweeps")
    parser.add_argument("--planners", nargs="+", default=PLANNERS)
    parser.add_argument("--settings", nargs="+", default=list(SETTINGS), choices=list(SETTINGS),
                        help="the SR2L settings trained (the report shows every setting, '-' where not run)")
    run_study(parser.parse_args(argv), ROOT, plan, report, "planners.md")

if __name__ == "__main__":
    main()
