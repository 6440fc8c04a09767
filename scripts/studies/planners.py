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

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path


from cep.analysis.convergence import DURING_TRAINING
from cep.analysis.report import add_paired, cell_key, collect_cells, markdown_table, table1_rows
from cep.analysis.report import convergence_episode
from cep.runs.checkpoints import latest_checkpoint
from cep.runs.config import ConfigError
from cep.runs.records import read_rows
from cep.runs.scheduler import Step, run_steps

ROOT = Path(__file__).resolve().parents[2]
PLANNERS = ["pfm", "pfm_kb1", "straight", "search", "noisy"]
CELLS = [(1.5, 1.5, 30), (1.0, 1.0, 10), (1.0, 1.0, 20), (1.0, 1.0, 30), (1.0, 1.0, 40), (1.0, 1.0, 50)]
SETTINGS = {"defaults": [], "algorithm1": ["experiment=paper/algorithm1"]}


def cep(*args: str) -> list[str]:
    return [sys.executable, "-m", *args]


def run(cmd: list[str]) -> float:
    start = time.perf_counter()
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)
    return round(time.perf_counter() - start, 1)


def cell_folder(cell: tuple) -> str:
    v, r, m = cell
    return f"V{v}_R{r}_m{m}"


def sweeps(chosen: list[str], folder: Path, episodes: int) -> list[tuple[list[str], list[Path]]]:
    """The two commands that play the study's cells (the five V' = R' = 1 cells; the default cell), each with the
    evaluation files it writes."""
    common = ["eval.bank=test", f"eval.episodes={episodes}", "hydra/launcher=basic", f"hydra.sweep.dir={folder}",
              "hydra.sweep.subdir=V${speed_ratio}_R${sensing_ratio}_m${pursuers}"]
    made = [folder / cell_folder(c) / "evaluation.json" for c in CELLS]
    return [(cep("cep.evaluate", "-m", *chosen, "pursuers=10,20,30,40,50", "ratios=v1_r1", *common), made[1:]),
            (cep("cep.evaluate", "-m", *chosen, "pursuers=30", "ratios=v15_r15", *common), made[:1])]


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


def resumed(folder: Path) -> list[str] | None:
    """An interrupted training goes on from its newest complete checkpoint."""
    try:
        latest_checkpoint(folder)
    except ConfigError:
        return None
    return cep("cep.train", f"resume={folder}")


def steps(args) -> list[Step]:
    """Every training and sweep not yet finished (a re-run skips what exists), trainings first."""
    trainings, evaluations = [], []

    def add(to: list, name: str, command: list[str], made: list[Path], after: tuple = ()) -> None:
        if not all(path.is_file() for path in made):
            to.append(Step(name, command, after))

    for planner in args.planners:
        for k, (command, made) in enumerate(sweeps(["agent=planner", f"planner={planner}"],
                                                   args.work / "alone" / planner, args.episodes)):
            add(evaluations, f"alone_{planner}_{k}", command, made)
        for setting, overrides in SETTINGS.items():
            if reused(args, planner, setting):
                continue
            for seed in args.seeds:
                folder = run_folder(args, planner, setting, seed)
                name = f"train_{planner}_{setting}_{seed}"
                command = cep("cep.train", "agent=sr2l", f"planner={planner}", *overrides, f"seed={seed}",
                              *DURING_TRAINING, "eval.bank=test", "train.progress_bar=false", *args.train_override,
                              f"hydra.run.dir={folder}")
                add(trainings, name, resumed(folder) or command, [folder / "metrics.json"])
                after = (name,) if any(s.name == name for s in trainings) else ()
                for policy in ("deployed", "actor"):
                    for k, (command, made) in enumerate(sweeps(
                            ["agent=sr2l", f"model={folder}", f"eval.policy={policy}"],
                            eval_folder(args, planner, setting, policy, seed), args.episodes)):
                        add(evaluations, f"eval_{planner}_{setting}_{policy}_{seed}_{k}", command, made, after)
    return trainings + evaluations


def rows_of(folder: Path, label: str, seed) -> list[dict]:
    return [r for r in table1_rows({label: collect_cells(folder)}, seed) if cell_key(r) in CELLS]


def mean_escape(rows: list[dict]) -> float | None:
    found = [r["escape_pct"] for r in rows if "escape_pct" in r]
    return round(sum(found) / len(found), 2) if found else None


def plateau(run: Path) -> int | None:
    path = run / "episodes.csv"
    return convergence_episode([r["reward_per_step"] for r in read_rows(path)]) if path.is_file() else None


def report(args) -> dict:
    summary, table = {"cells": [list(c) for c in CELLS], "planners": {}}, []
    iac = [plateau(args.reuse / "runs" / f"iac_seed{s}") for s in args.seeds] if args.reuse else []
    iac_rows = [r for s in args.seeds for r in rows_of(args.reuse / "table1" / "iac" / f"seed{s}", "iac", s)] \
        if args.reuse else []
    for planner in args.planners:
        alone = rows_of(args.work / "alone" / planner, "alone", None)
        entry = {"alone": mean_escape(alone), "alone_v1_50": next((r.get("escape_pct") for r in alone
                                                                  if cell_key(r) == (1.0, 1.0, 50)), None)}
        for setting in SETTINGS:
            for policy in ("deployed", "actor"):
                per_seed, verdicts = [], []
                for seed in args.seeds:
                    mine = rows_of(eval_folder(args, planner, setting, policy, seed), "sr2l", seed)
                    against = add_paired([*[{**r, "agent": "alone"} for r in alone], *mine], "alone")
                    per_seed.append(mean_escape(mine))
                    verdicts.append([r.get("vs_alone") for r in against if r["agent"] == "sr2l"])
                entry[f"{setting}_{policy}"] = per_seed
                entry[f"{setting}_{policy}_vs_alone"] = [{v: vs.count(v) for v in ("above", "tied", "below")}
                                                         for vs in verdicts]
            entry[f"{setting}_plateau"] = [plateau(run_folder(args, planner, setting, s)) for s in args.seeds]
        summary["planners"][planner] = entry
        table.append([planner, entry["alone"], _seeds(entry["defaults_deployed"]),
                      _wins(entry["defaults_deployed_vs_alone"]), _seeds(entry["defaults_actor"]),
                      _seeds(entry["algorithm1_deployed"]), _wins(entry["algorithm1_deployed_vs_alone"]),
                      _seeds(entry["algorithm1_actor"]), _seeds(entry["defaults_plateau"]),
                      _seeds(entry["algorithm1_plateau"])])
    summary["iac"] = {"escape": mean_escape(iac_rows), "plateau": iac}
    table.append(["IAC (no planner)", "-", "-", "-", mean_escape(iac_rows), "-", "-", "-", _seeds(iac), "-"])
    lines = ["# SR2L with planners of different quality", "",
             f"Mean escape % over the default cell and the five V' = R' = 1 cells, {args.episodes} test-bank episodes "
             f"a cell, training seeds {', '.join(map(str, args.seeds))} (one value per seed); against the planner "
             "alone on the same episodes: the cells strictly above / tied / strictly below (McNemar, p < 0.05), per "
             "seed; the episode where the training reward per step reaches its plateau (Fig. 5's rule).", "",
             *markdown_table(["planner", "alone", "SR2L deployed", "vs alone", "its actor alone",
                              "Algorithm 1 deployed", "vs alone", "its actor alone", "plateau episode",
                              "Algorithm 1 plateau"], table)]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "planners.md").write_text("\n".join(lines) + "\n")
    (args.out / "planners.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _seeds(values) -> str:
    values = [v for v in values if v is not None]
    return " / ".join(f"{v:g}" for v in values) if values else "-"


def _wins(verdicts: list[dict]) -> str:
    return " / ".join(f"{v['above']}-{v['tied']}-{v['below']}" for v in verdicts)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--planners", nargs="+", default=PLANNERS)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--work", type=Path, default=ROOT / "outputs" / "studies" / "planners")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "planners")
    parser.add_argument("--reuse", type=Path, default=ROOT / "outputs" / "reproduce",
                        help="the reproduction's work folder: its SR2L (pfm) and IAC runs and IAC sweeps")
    parser.add_argument("--train-override", nargs="*", default=[], metavar="KEY=VALUE",
                        help="overrides for every training, e.g. train.episodes=10 for a quick try")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args(argv)
    args.work, args.out = args.work.resolve(), args.out.resolve()
    args.reuse = args.reuse.resolve() if args.reuse and args.reuse.exists() else None
    if not args.report_only:
        run_steps(steps(args), args.jobs, run)
    print(json.dumps(report(args)["planners"], indent=1))


if __name__ == "__main__":
    main()
