"""The oracle's ceiling: ``planner=oracle`` (it plans on the true simulator, so it is not deployable) at several
budgets against the pursuit strategies, beside PFM and the heading search on the same test-bank episodes (the first
``--episodes`` of each cell's bank), in the default cell and the five cells V' = R' = 1. Writes results/oracle/.

    python scripts/studies/oracle.py                                             # days of one core: run it in parts
    python scripts/studies/oracle.py --strategies intercept --cells 50 --episodes 200    # the hardest cell, hours

Resumable: the episodes are played in chunks of ``--chunk``, and each finished chunk joins
results/oracle/episodes.csv at once; a run (on any machine, from a clean clone) plays only the chunks that file lacks.
The oracle's cost is reported beside the env step's: wall milliseconds per env step of each row, measured in the
same processes.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from cep.analysis.report import markdown_table
from cep.analysis.significance import paired
from cep.runs.banks import named_bank
from cep.runs.config import TrainRun
from cep.runs.groups import build_planner, group_option, group_options
from cep.runs.paper import DEFAULT_CELL
from cep.runs.records import code_version, read_rows, write_json, write_rows
from cep.runs.scheduler import in_processes
from cep.runs.studies import CELLS, cell_folder

ROOT = Path(__file__).resolve().parents[2]  # the repository: the studies run from it and write under it

#: the rows: planners by their conf/planner/ option and overrides; the oracle's budget is headings x horizon
#: simulated steps a decision (a decision every ``replan`` steps)
ROWS = {
    "pfm": ("pfm", {}),
    "search": ("search", {}),
    "oracle_20": ("oracle", {"headings": 4, "horizon": 5}),
    "oracle_80": ("oracle", {"headings": 8, "horizon": 10}),
    "oracle_320": ("oracle", {"headings": 16, "horizon": 20}),
}
PLANNERS = ("pfm", "search")  # deployable: the best of them per cell is what the oracle is compared with
#: every strategy of conf/pursuit/ but the learned one (it needs a model of its own: scripts/studies/pursuit.py)
STRATEGIES = tuple(s for s in group_options("pursuit") if s != "learned")
FIELDS = ("row", "strategy", "cell", "seed", "escaped", "captured", "timed_out", "steps", "code")


def env_kwargs(strategy: str, cell: tuple) -> dict:
    v, r, m = cell
    return replace(TrainRun(), speed_ratio=v, sensing_ratio=r, pursuers=m,
                   pursuit=group_option("pursuit", strategy)).env_kwargs()  # a learned strategy's model with it


def play_chunk(row: str, strategy: str, cell: tuple, seeds: list[int], code: str) -> tuple[list[dict], float, int]:
    """One chunk of episodes of one row: their outcome rows (``code``: the commit that played them), the wall seconds
    and the env steps they took."""
    import torch

    from cep.agents.policies import PlannerPolicy
    from cep.runs.episodes import run_episodes

    torch.set_num_threads(1)
    option, overrides = ROWS[row]
    policy = PlannerPolicy(build_planner({**group_option("planner", option), **overrides}))
    start = time.perf_counter()
    episodes = run_episodes(env_kwargs(strategy, cell), policy, seeds, batch=1)
    seconds = time.perf_counter() - start
    rows = [{"row": row, "strategy": strategy, "cell": cell_folder(cell), "seed": e.seed, "escaped": int(e.escaped),
             "captured": int(e.captured), "timed_out": int(e.timed_out), "steps": e.steps, "code": code}
            for e in episodes]
    return rows, seconds, sum(e.steps for e in episodes)


def chunks(args, done: set) -> list[tuple]:
    """The chunks still to play, the cheap rows first, each (row, strategy, cell, seeds)."""
    first = named_bank("test")
    todo = []
    for row in args.rows:
        for strategy in args.strategies:
            for cell in args.cells:
                for k in range(0, args.episodes, args.chunk):
                    seeds = list(range(first + k, first + min(k + args.chunk, args.episodes)))
                    if any((row, strategy, cell_folder(cell), s) not in done for s in seeds):
                        todo.append((row, strategy, cell, seeds))
    return todo


def played(path: Path) -> tuple[list[dict], set]:
    rows = read_rows(path) if path.is_file() else []
    return rows, {(r["row"], r["strategy"], r["cell"], int(r["seed"])) for r in rows}


def ms_per_step(spent: dict) -> dict:
    return {key: round(1000 * seconds / steps, 2) for key, (seconds, steps) in spent.items() if steps}


def report(args, rows: list[dict], spent: dict) -> None:
    """results/oracle/oracle.json and oracle.md from every episode played so far (``spent``: wall seconds and env
    steps per row, strategy and cell, summed over the chunks)."""
    costs = ms_per_step(spent)
    outcomes: dict = {}
    for r in rows:
        outcomes.setdefault((r["strategy"], r["cell"], r["row"]), {})[int(r["seed"])] = bool(int(r["escaped"]))
    found = []
    for strategy in STRATEGIES:
        for cell in CELLS:
            name = cell_folder(cell)
            mine = {row: outcomes.get((strategy, name, row), {}) for row in ROWS}
            if not any(mine.values()):
                continue
            planners = [p for p in PLANNERS if mine[p]]
            for row in ROWS:
                if not mine[row]:
                    continue
                seeds = sorted(mine[row])
                entry = {"strategy": strategy, "cell": name, "row": row, "episodes": len(seeds),
                         "escape_pct": round(100 * sum(mine[row].values()) / len(seeds), 2),
                         "ms_per_env_step": costs.get(f"{row}/{strategy}/{name}")}
                # against the best deployable planner on the same episodes (the oracle's first episodes of the bank)
                shared = [p for p in planners if all(s in mine[p] for s in seeds)]
                if row not in PLANNERS and shared:
                    best = max(shared, key=lambda p: sum(mine[p][s] for s in seeds))
                    test = paired([mine[row][s] for s in seeds], [mine[best][s] for s in seeds])
                    entry.update(best_planner=best, best_planner_pct=round(100 * sum(mine[best][s] for s in seeds)
                                                                           / len(seeds), 2),
                                 only_oracle=test.only_policy, only_planner=test.only_baseline, p=test.p,
                                 verdict=test.verdict)
                found.append(entry)
    args.out.mkdir(parents=True, exist_ok=True)
    write_json({"rows": {row: {"planner": option, **overrides} for row, (option, overrides) in ROWS.items()},
                "bank": "test", "cells": found, "costs_ms_per_env_step": ms_per_step(spent),
                "spent": spent}, args.out / "oracle.json")
    table = [[e["strategy"], e["cell"], e["row"], e["episodes"], f"{e['escape_pct']:g}",
              "-" if e.get("ms_per_env_step") is None else f"{e['ms_per_env_step']:g}",
              e.get("best_planner", "-"), e.get("verdict", "-"),
              "-" if "p" not in e else f"{e['p']:.3g}"] for e in found]
    lines = ["# The oracle's ceiling", "",
             "planner=oracle plans on the true simulator (restored snapshots): not deployable, an upper reference. "
             "Escape % on the first episodes of the test bank of each cell; the oracle against the best deployable "
             "planner of the cell on the same episodes (McNemar's exact test, p < 0.05); wall ms per env step of "
             "each row on the machine of the run (the oracle's cost beside the planners').", "",
             *markdown_table(["pursuit", "cell", "row", "episodes", "escape %", "ms per env step", "best planner",
                              "vs best planner", "p"], table)]
    (args.out / "oracle.md").write_text("\n".join(lines) + "\n")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rows", nargs="+", default=list(ROWS), choices=list(ROWS))
    parser.add_argument("--strategies", nargs="+", default=list(STRATEGIES), choices=list(STRATEGIES))
    parser.add_argument("--cells", type=int, nargs="+", default=None, metavar="PURSUERS",
                        help="the V' = R' = 1 cells by pursuer count (0: the default cell); all six by default")
    parser.add_argument("--episodes", type=int, default=200, help="the first episodes of each cell's test bank")
    parser.add_argument("--chunk", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "oracle")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args(argv)
    args.cells = CELLS if args.cells is None else [DEFAULT_CELL if m == 0 else (1.0, 1.0, m) for m in args.cells]
    path, summary = args.out / "episodes.csv", args.out / "oracle.json"
    rows, done = played(path)
    # wall seconds and env steps per row, strategy and cell, summed over chunks (any machine's: a rough cost)
    spent = json.loads(summary.read_text())["spent"] if summary.is_file() else {}
    todo = [] if args.report_only else chunks(args, done)
    print(f"{len(todo)} chunks to play", flush=True)
    code = code_version(ROOT)
    for (row, strategy, cell, seeds, _), (new, seconds, steps) in in_processes(
            play_chunk, [(*chunk, code) for chunk in todo], args.jobs):
        rows += new
        key = f"{row}/{strategy}/{cell_folder(cell)}"
        spent[key] = [spent.get(key, [0.0, 0])[0] + seconds, spent.get(key, [0.0, 0])[1] + steps]
        args.out.mkdir(parents=True, exist_ok=True)
        write_rows(sorted(rows, key=lambda r: (r["row"], r["strategy"], r["cell"], int(r["seed"]))), path, FIELDS)
        print(f"{key}: seeds {seeds[0]}-{seeds[-1]}, {steps / seconds:.0f} env steps/s", flush=True)
        report(args, rows, spent)
    report(args, rows, spent)


if __name__ == "__main__":
    main()
