"""The strongest evader's benchmark: planners, the oracle's ceiling and the learned evaders against every pursuit
strategy, on the same test-bank episodes of the default cell and the five cells V' = R' = 1; writes
results/benchmark/.

    python scripts/studies/benchmark.py                         # trains what is missing, then plays: many hours
    python scripts/studies/benchmark.py --strategies intercept --cells 50     # the target's cell first
    python scripts/studies/benchmark.py --report-only
    python scripts/studies/benchmark.py --replay --rows finetune --cells 50     # a run trained again: the same?
    python scripts/studies/benchmark.py --bank tuning --rows search mixture mixture_motion --seeds 1 --cells 50 \
        --strategies intercept                                  # choosing between methods: the tuning bank

Rows: PFM and the heading search (deployable planners); the oracle at its budgets (read from results/oracle/, never
played here: its own study plays it, on the first episodes of the same banks); SR2L deployed and its actor alone and IAC
trained the paper's 1000 episodes (the reproduction's runs); ``study/actor_alone``'s actor; and the methods that learn
beyond the scaffold, each ``experiment=study/<name>``: ``finetune`` (SAC alone from the actor_alone run of the same
seed), ``jump_start``, ``mixture`` and its variants ``mixture_motion`` (the echoes' motion observed) and ``mixture_v1``
(trained on the V' = 1 cells only; both screened out on the tuning bank, as were oracle_weighted and oracle_anchored_40:
SCREENED) and ``mixture_iterated`` (expert iteration: five distillations, each taught by the deployed policy of the one
before, the validated best kept); and ``oracle_distil``, the actor_alone run's actor taught again by the oracle at
budget 20 (``scripts/distil.py``, ``train.distil_teacher=oracle_20``: privileged labels, an actor that plays from what
it senses); and ``oracle_anchored``, the mixture_iterated run's actor taught again by the anchored oracle (its own
actions, corrected only where its own rollout on the true simulator is caught and a held heading's is not), and
``oracle_anchored_2``, the same again from oracle_anchored's actor; ``oracle_weighted``, oracle_anchored with the
corrected states weighing more in the fit (``train.distil_corrected_weight``), ``oracle_anchored_1000``, with 1000
episodes a round, and ``oracle_anchored_40``, its oracle looking 40 steps ahead. A learned row plays its actor alone
unless it says deployed. A run is found in --work/runs/<row>_seed<k>, then results/paper/models/ (the committed models),
then the reproduction's folder (--reuse); a missing one of the study's own methods is trained (resumable). Every (row,
seed, strategy, cell) is 1000 episodes (--episodes), their outcomes kept as bits in results/benchmark/outcomes.json the
moment they are played, so a re-run plays only what that file lacks. Each learned row is paired with the best deployable
planner of its column and cell on the same episodes (McNemar's exact test, p < 0.05), and scored by the share of the gap
between that planner and the oracle's largest budget it closes.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from dataclasses import replace
from pathlib import Path

from cep.analysis.report import markdown_table
from cep.analysis.significance import paired
from cep.analysis.studies import per_seed
from cep.runs.banks import named_bank
from cep.runs.config import TrainRun
from cep.runs.groups import build_planner, group_option, group_options
from cep.runs.paper import DEFAULT_CELL
from cep.runs.records import bits, code_version, unbits, write_json
from cep.runs.scheduler import Step, command, in_processes, run_steps
from cep.runs.studies import CELLS, cell_folder, runner

ROOT = Path(__file__).resolve().parents[2]  # the repository: the studies run from it and write under it

#: the rows: (what plays, its planner option or its run's name, the mode of a run's policy)
PLANNERS = {"pfm": "pfm", "search": "search"}
LEARNED = {
    "sr2l": ("sr2l", "deployed"),
    "sr2l_actor": ("sr2l", "actor"),
    "iac_1000": ("iac_1000", "deployed"),
    "actor_alone": ("actor_alone", "actor"),
    "finetune": ("finetune", "actor"),
    "jump_start": ("jump_start", "actor"),
    "mixture": ("mixture", "actor"),
    "mixture_motion": ("mixture_motion", "actor"),
    "mixture_v1": ("mixture_v1", "actor"),
    "mixture_iterated": ("mixture_iterated", "actor"),
    "oracle_distil": ("oracle_distil", "actor"),
    "oracle_anchored": ("oracle_anchored", "actor"),
    "oracle_anchored_2": ("oracle_anchored_2", "actor"),
    "oracle_weighted": ("oracle_weighted", "actor"),
    "oracle_anchored_1000": ("oracle_anchored_1000", "actor"),
    "oracle_anchored_40": ("oracle_anchored_40", "actor"),
}
#: variants chosen against on the tuning bank (results/benchmark/tuning/): test-bank rows only where --rows names them
SCREENED = ("mixture_motion", "mixture_v1", "oracle_weighted", "oracle_anchored_40")
#: the study's own trainings: run name -> the experiment; finetune starts from the actor_alone run of its seed
METHODS = {"actor_alone": "study/actor_alone", "finetune": "study/finetune", "jump_start": "study/jump_start",
           "mixture": "study/mixture", "mixture_motion": "study/mixture_motion", "mixture_v1": "study/mixture_v1",
           "mixture_iterated": "study/mixture_iterated"}
#: the runs distilled again from another row's run of the same seed (scripts/distil.py): row -> (that row, the
#: overrides). oracle_distil: the actor_alone run, DAgger labelled by the oracle at budget 20; oracle_anchored: the
#: mixture_iterated run, labelled by the anchored oracle (its actor's own actions, corrected where it is about to be
#: caught); each 3 rounds of 200 episodes on the ten V' = 1 cells against the interceptors
DAGGER_ON_THE_V1_CELLS = ["train.distil_rounds=3", "train.distil_episodes=200", "train.cells=table1_v1",
                          "pursuit=intercept"]
ANCHORED = ["train.distil_teacher=oracle_anchored", *DAGGER_ON_THE_V1_CELLS]
DISTILLED = {"oracle_distil": ("actor_alone", ["train.distil_teacher=oracle_20", *DAGGER_ON_THE_V1_CELLS]),
             "oracle_anchored": ("mixture_iterated", ANCHORED),
             "oracle_anchored_2": ("oracle_anchored", ANCHORED),  # the oracle correcting the corrected actor
             # oracle_anchored with its corrections (about 1% of the labels) weighing 30 labels each in the fit
             "oracle_weighted": ("mixture_iterated", [*ANCHORED, "train.distil_corrected_weight=30"]),
             # oracle_anchored with 1000 episodes a round, not 200: five times the states it corrects
             "oracle_anchored_1000": ("mixture_iterated", [*ANCHORED, "train.distil_episodes=1000"]),
             # oracle_anchored looking 40 steps ahead, not 20 (conf/planner/oracle_anchored_40.yaml)
             "oracle_anchored_40": ("mixture_iterated", ["train.distil_teacher=oracle_anchored_40",
                                                         *DAGGER_ON_THE_V1_CELLS])}
ORACLE = ROOT / "results" / "oracle" / "oracle.json"
#: every strategy of conf/pursuit/ but ``learned`` (a template that needs a model path; strongest is its trained one)
STRATEGIES = tuple(s for s in group_options("pursuit") if s != "learned")
TARGET_KEY = ("intercept", (1.0, 1.0, 50))  # the target's (strategy, cell) as key() takes them
TARGET = (TARGET_KEY[0], cell_folder(TARGET_KEY[1]))
#: the rows trained from another row's run of the same seed (it must exist first): row -> that row
STARTS_FROM = {"finetune": "actor_alone", **{row: base for row, (base, _) in DISTILLED.items()}}
#: each method paired with what it builds on (mixture_iterated: the mixture training of the same seed and settings,
#: its distillation iterated)
BASES = {"finetune": "actor_alone", "mixture_iterated": "mixture", **STARTS_FROM}  # in the report's order


def key(row: str, seed: int | None, strategy: str, cell: tuple) -> str:
    return f"{row}/{'-' if seed is None else seed}/{strategy}/{cell_folder(cell)}"


def find_run(args, row: str, seed: int) -> Path:
    """Where the run of ``row``'s training and ``seed`` is (the first of the study's, the committed, the reuse
    folder's that holds a model), else where the study trains it."""
    name = f"{LEARNED[row][0]}_seed{seed}"
    for folder in (args.work / "runs", ROOT / "results" / "paper" / "models", args.reuse / "runs"):
        if (folder / name / "model.zip").is_file():
            return folder / name
    return args.work / "runs" / name


def base_step(steps: list[Step], base: str, seed: int) -> tuple[str, ...]:
    """The training (or distillation) of ``base`` a run of ``seed`` starts from, where it is among ``steps`` (else
    it is done)."""
    name = f"{'distil' if base in DISTILLED else 'train'}_{base}_{seed}"
    return (name,) if any(step.name == name for step in steps) else ()


def rows_to_train(args, seed: int) -> set[str]:
    """The learned rows of --rows whose run of ``seed`` has no model, and the base runs those start from that have none
    either (a base's base too)."""
    missing = {row for row in args.rows if row in LEARNED and not (find_run(args, row, seed) / "model.zip").is_file()}
    while True:
        bases = {STARTS_FROM[row] for row in missing if row in STARTS_FROM}
        more = {b for b in bases if b not in missing and not (find_run(args, b, seed) / "model.zip").is_file()}
        if not more:
            return missing
        missing |= more


def trainings(args) -> list[Step]:
    """The study's own runs still to train (or to resume), each after the run it starts from (finetune's and the
    distilled rows' base, trained too where the rows need it)."""
    steps = []
    for seed in args.seeds:
        rows = rows_to_train(args, seed)
        needed = {LEARNED[row][0] for row in rows}
        for name, experiment in METHODS.items():
            if name not in needed:
                continue
            folder = find_run(args, name if name in LEARNED else "actor_alone", seed)
            if (folder / "model.zip").is_file() and (folder / "metrics.json").is_file() or \
                    folder.parent != args.work / "runs":
                continue
            extra, after = [], ()
            if name == "finetune":
                base = find_run(args, "actor_alone", seed)
                extra, after = [f"train.init_from={base}"], base_step(steps, "actor_alone", seed)
            resume = (folder / "checkpoints").is_dir()
            train = command("cep.train", f"resume={folder}") if resume else command(
                "cep.train", f"experiment={experiment}", f"seed={seed}", *extra, *args.train_override,
                "train.progress_bar=false", f"hydra.run.dir={folder}")
            steps.append(Step(f"train_{name}_{seed}", train, after))
        for row, (base_row, overrides) in DISTILLED.items():  # in order: a base before what is distilled from it
            folder = find_run(args, row, seed)
            if row in rows and not (folder / "model.zip").is_file():
                base = find_run(args, base_row, seed)
                shutil.rmtree(folder, ignore_errors=True)  # scripts/distil.py writes a new folder: an unfinished one
                steps.append(Step(f"distil_{row}_{seed}", [sys.executable, str(ROOT / "scripts" / "distil.py"),
                                                           str(base), str(folder), *overrides],
                                  base_step(steps, base_row, seed)))
    return steps


def env_kwargs(args, row: str, seed: int | None, strategy: str, cell: tuple) -> dict:
    """The cell's env with ``strategy``'s pursuers: a run's own env (its observation) for a learned row."""
    v, r, m = cell
    base = TrainRun()
    if row in LEARNED:
        from cep.runs.run_files import load_run_config

        base = load_run_config(find_run(args, row, seed))
    cfg = replace(base, speed_ratio=v, sensing_ratio=r, pursuers=m, pursuit=group_option("pursuit", strategy))
    return cfg.env_kwargs()


def play(args, row: str, seed: int | None, strategy: str, cell: tuple, code: str) -> tuple[str, dict]:
    """The outcomes of the first ``--episodes`` episodes of ``--bank`` of one (row, seed, strategy, cell), as bits."""
    import torch

    from cep.agents.policies import PlannerPolicy, load_policy
    from cep.runs.episodes import run_episodes

    torch.set_num_threads(1)
    if row in PLANNERS:
        policy = PlannerPolicy(build_planner(group_option("planner", PLANNERS[row])))
    else:
        policy = load_policy(find_run(args, row, seed), LEARNED[row][1])
    start = time.perf_counter()
    seeds = list(range(named_bank(args.bank), named_bank(args.bank) + args.episodes))
    episodes = run_episodes(env_kwargs(args, row, seed, strategy, cell), policy, seeds)
    return key(row, seed, strategy, cell), {
        "episodes": len(episodes), "escaped": bits([e.escaped for e in episodes]),
        "captured": bits([e.captured for e in episodes]), "seconds": round(time.perf_counter() - start, 1),
        "code": code}


def seed_order(seed: int | None) -> int:
    """A planner's row (no seed) before the learned rows' seeds."""
    return -1 if seed is None else seed


def seeds_of(args, row: str) -> list[int | None]:
    return [None] if row in PLANNERS else args.seeds


def to_play(args, outcomes: dict) -> list[tuple]:
    """(row, seed, strategy, cell) still to play: the planners first, then the learned rows whose run has a model."""
    todo = []
    for row in args.rows:
        for seed in seeds_of(args, row):
            if seed is not None and not (find_run(args, row, seed) / "model.zip").is_file():
                continue
            for strategy in args.strategies:
                for cell in args.cells:
                    if outcomes.get(key(row, seed, strategy, cell), {}).get("episodes") != args.episodes:
                        todo.append((row, seed, strategy, cell))
    return todo


def replay(args, outcomes: dict) -> tuple[int, list[str]]:
    """The recorded (row, seed, strategy, cell) of the selection whose runs exist, played again: how many, and the
    keys of those whose escapes or captures differ from the record."""
    items = [item for item in to_play(args, {}) if outcomes.get(key(*item), {}).get("episodes") == args.episodes]
    differing = []
    for _, (name, record) in in_processes(play, [(args, *item, "replay") for item in items], args.jobs):
        if (record["escaped"], record["captured"]) != (outcomes[name]["escaped"], outcomes[name]["captured"]):
            differing.append(name)
    print(f"{len(items)} replayed, {len(differing)} differing from outcomes.json", flush=True)
    return len(items), sorted(differing)


def oracle_ceiling() -> dict:
    """The oracle's escape % at its largest budget measured, per (strategy, cell), with the budget and episodes."""
    if not ORACLE.is_file():
        return {}
    found = {}
    rows = json.loads(ORACLE.read_text())["cells"]
    for entry in rows:
        if not entry["row"].startswith("oracle_"):
            continue
        budget = int(entry["row"].split("_")[1])
        here = found.get((entry["strategy"], entry["cell"]))
        if here is None or budget > here["budget"]:
            found[(entry["strategy"], entry["cell"])] = {"budget": budget, "escape_pct": entry["escape_pct"],
                                                         "episodes": entry["episodes"]}
    return found


def recorded_seeds(args, outcomes: dict) -> list[int]:
    """The training seeds of --seeds and of every learned row's outcome recorded: a report covers them all, whatever
    seeds --seeds chose to play."""
    return sorted(set(args.seeds) | {int(name.split("/")[1]) for name in outcomes if name.split("/")[1] != "-"})


def report(args, outcomes: dict) -> dict:
    """results/benchmark/benchmark.json and benchmark.md from every outcome played so far."""
    args = argparse.Namespace(**{**vars(args), "seeds": recorded_seeds(args, outcomes)})
    ceiling, cells_out = oracle_ceiling() if args.bank == "test" else {}, []  # the oracle played the test bank

    def escapes(k: str) -> list[bool] | None:
        found = outcomes.get(k)
        return unbits(found["escaped"], found["episodes"]) if found else None

    for strategy in STRATEGIES:
        for cell in CELLS:
            planners = {p: escapes(key(p, None, strategy, cell)) for p in PLANNERS}
            planners = {p: e for p, e in planners.items() if e is not None}
            if not planners:
                continue
            best = max(planners, key=lambda p: sum(planners[p]))
            best_pct = 100 * sum(planners[best]) / len(planners[best])
            top = ceiling.get((strategy, cell_folder(cell)))
            for row in [*PLANNERS, *LEARNED]:
                for seed in seeds_of(args, row):
                    mine = escapes(key(row, seed, strategy, cell))
                    if mine is None:
                        continue
                    pct = 100 * sum(mine) / len(mine)
                    entry = {"strategy": strategy, "cell": cell_folder(cell), "row": row, "seed": seed,
                             "episodes": len(mine), "escape_pct": round(pct, 2), "best_planner": best,
                             "best_planner_pct": round(best_pct, 2)}
                    if row not in PLANNERS or row != best:
                        test = paired(mine, planners[best])
                        entry.update(only_row=test.only_policy, only_planner=test.only_baseline, p=test.p,
                                     verdict=test.verdict)
                    if top is not None:
                        entry["oracle_pct"], entry["oracle_budget"] = top["escape_pct"], top["budget"]
                        gap = top["escape_pct"] - best_pct
                        entry["gap_closed"] = round((pct - best_pct) / gap, 3) if gap > 0 else None
                    cells_out.append(entry)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "benchmark.json"
    summary = {"bank": args.bank, "episodes": args.episodes, "target": {"strategy": TARGET[0], "cell": TARGET[1],
                                                                     "escape_pct": 85.0}, "cells": cells_out,
               "runs": trained_runs(args, json.loads(path.read_text()).get("runs", {}) if path.is_file() else {})}
    summary["against_base"] = against_base(args, escapes)
    write_json(summary, path)
    (args.out / "benchmark.md").write_text(markdown_report(args, cells_out, ceiling) + base_table(
        summary["against_base"]))
    return summary


def against_base(args, escapes) -> list[dict]:
    """Each method that starts from another row's run, paired with that run of the same seed in the target's cell
    (McNemar's exact test on the same episodes): does the method add to what it starts from?"""
    found = []
    for row, base in BASES.items():
        for seed in args.seeds:
            mine, theirs = (escapes(key(r, seed, *TARGET_KEY)) for r in (row, base))
            if mine is None or theirs is None:
                continue
            test = paired(mine, theirs)
            found.append({"row": row, "base": base, "seed": seed, "escape_pct": round(100 * sum(mine) / len(mine), 2),
                          "base_pct": round(100 * sum(theirs) / len(theirs), 2), "only_row": test.only_policy,
                          "only_base": test.only_baseline, "p": test.p, "verdict": test.verdict})
    return found


def base_table(found: list[dict]) -> str:
    if not found:
        return ""
    return "\n".join(["", "## Each method against the run it starts from", "",
                      f"{TARGET[0]}, {TARGET[1]}: each method's actor alone and its base's, of the same seed, on the "
                      "same episodes (McNemar's exact test, p < 0.05; only: the episodes one of them alone escapes).",
                      "", *markdown_table(["row", "base", "seed", "escape %", "base's", "only row / only base", "p",
                                           "vs base"],
                                          [[e["row"], e["base"], e["seed"], f"{e['escape_pct']:g}",
                                            f"{e['base_pct']:g}", f"{e['only_row']} / {e['only_base']}",
                                            f"{e['p']:.3g}", e["verdict"]] for e in found]), ""])


def default_rows(bank: str) -> list[str]:
    """Every row on the tuning bank; on the test bank, every row but those the tuning bank screened out."""
    return [row for row in [*PLANNERS, *LEARNED] if bank == "tuning" or row not in SCREENED]


def trained_runs(args, before: dict) -> dict:
    """Each learned row's run folder per seed (relative to the repository): those with a model on this machine, and
    those ``before`` (the report written before) names that are not here (outputs/ is this machine's: a run trained
    elsewhere played what outcomes.json records of it; a name stays as long as the report does, as the outcomes do)."""
    found = {}
    for row in LEARNED:
        for seed in args.seeds:
            folder = find_run(args, row, seed)
            if (folder / "model.zip").is_file():
                name = str(folder.relative_to(ROOT)) if folder.is_relative_to(ROOT) else folder.name
                found.setdefault(row, {})[str(seed)] = name
            elif str(seed) in before.get(row, {}):
                found.setdefault(row, {})[str(seed)] = before[row][str(seed)]
    return found


def markdown_report(args, found: list[dict], ceiling: dict) -> str:
    lines = ["# The strongest evader's benchmark", "",
             f"Escape % on the first {args.episodes} {args.bank}-bank episodes of each cell, per training seed; each "
             "row against the best deployable planner (PFM or the heading search) of its column and cell on the same "
             "episodes (McNemar's exact test, p < 0.05: above / tied / below); *gap closed*: (row - best planner) / "
             "(oracle - best planner), the oracle at its largest budget measured (results/oracle/, "
             "its own episode count).", ""]
    target = [e for e in found if (e["strategy"], e["cell"]) == TARGET]
    if target:
        top = ceiling.get(TARGET)
        lines += ["## Interceptors, 50 pursuers, V' = R' = 1 (the target: an actor alone >= 85% on each seed)", "",
                  f"Oracle: {top['escape_pct']:g}% at budget {top['budget']} ({top['episodes']} episodes)."
                  if top else "Oracle: not measured." if args.bank == "test" else
                  "Oracle: measured on the test bank only (results/oracle/).", "",
                  *markdown_table(["row", "seed", "escape %", "best planner", "vs best planner", "p", "gap closed"],
                                  [[e["row"], "-" if e["seed"] is None else e["seed"], f"{e['escape_pct']:g}",
                                    f"{e['best_planner']} {e['best_planner_pct']:g}", e.get("verdict", "-"),
                                    "-" if "p" not in e else f"{e['p']:.3g}",
                                    "-" if e.get("gap_closed") is None else f"{e['gap_closed']:g}"] for e in target]),
                  ""]
    for strategy in STRATEGIES:  # the columns played in more than one cell, cell by cell
        lines += per_cell_table(found, strategy)
    table = []
    for strategy in STRATEGIES:
        for row in [*PLANNERS, *LEARNED]:
            mine = [e for e in found if e["strategy"] == strategy and e["row"] == row]
            if not mine:
                continue
            counts = {v: sum(e.get("verdict") == v for e in mine) for v in ("above", "tied", "below")}
            seeds = sorted({e["seed"] for e in mine}, key=seed_order)
            means, counts_of = [], {len([e for e in mine if e["seed"] == s]) for s in seeds}
            for seed in seeds:  # a seed that played fewer cells than another says how many
                pcts = [e["escape_pct"] for e in mine if e["seed"] == seed]
                means.append(f"{sum(pcts) / len(pcts):.1f}" + (f" ({len(pcts)})" if len(counts_of) > 1 else ""))
            versus = f"{counts['above']}-{counts['tied']}-{counts['below']}" if sum(counts.values()) else "best"
            table.append([strategy, row, len({e['cell'] for e in mine}),
                          per_seed(seeds), " / ".join(means), versus])
    lines += coverage_table(args, found)
    lines += ["## Every column", "", "Mean escape % over the cells played, per seed (in brackets, how many, where "
              "the seeds of a row played different cells); cells strictly above / tied / strictly below the best "
              "planner, summed over seeds (*best*: the row is that planner).", "",
              *markdown_table(["pursuit", "row", "cells", "seeds", "escape % per seed", "vs best planner"], table)]
    return "\n".join(lines) + "\n"


def coverage_table(args, found: list[dict]) -> list[str]:
    """How much of the whole benchmark is played: per row and column, the (seed, cell) played of the bank's rows'
    seeds x the six cells (a planner: one seed)."""
    rows, played, whole = [], 0, 0
    for row in default_rows(args.bank):
        expected = len(seeds_of(args, row)) * len(CELLS)
        counts = [sum(e["row"] == row and e["strategy"] == strategy for e in found) for strategy in STRATEGIES]
        rows.append([row, *(f"{n}/{expected}" for n in counts)])
        played, whole = played + sum(counts), whole + expected * len(STRATEGIES)
    return ["## Coverage", "", f"(seed, cell) played of each row's seeds (a learned row: "
            f"{', '.join(map(str, args.seeds))}) x the {len(CELLS)} cells, per column: {played} of {whole} in all "
            "(`python scripts/studies/benchmark.py` plays the rest).", "",
            *markdown_table(["row", *STRATEGIES], rows), ""]


def per_cell_table(found: list[dict], strategy: str) -> list[str]:
    """The cells ``strategy``'s column was played in, one column each: every (row, seed)'s escape % and its verdict
    against the best planner of the cell (+ above, = tied, - below)."""
    mine = [e for e in found if e["strategy"] == strategy]
    cells = [cell_folder(c) for c in CELLS if any(e["cell"] == cell_folder(c) for e in mine)]
    if len(cells) < 2:
        return []
    mark = {"above": " +", "tied": " =", "below": " -"}
    rows = []
    for row in [*PLANNERS, *LEARNED]:
        for seed in sorted({e["seed"] for e in mine if e["row"] == row}, key=seed_order):
            here = {e["cell"]: e for e in mine if e["row"] == row and e["seed"] == seed}
            rows.append([row, "-" if seed is None else seed] + [
                f"{here[c]['escape_pct']:g}{mark.get(here[c].get('verdict'), '')}" if c in here else "-"
                for c in cells])
    return [f"## {strategy}: every cell played", "", "Escape % per cell (+ / = / -: strictly above, tied with, "
            "strictly below the best planner of the cell, McNemar's exact test on the same episodes).", "",
            *markdown_table([f"row ({strategy})", "seed", *cells], rows), ""]  # a header no other table has


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rows", nargs="+", default=None, choices=[*PLANNERS, *LEARNED],
                        help="every row by default, on the test bank those the tuning bank screened out excepted")
    parser.add_argument("--strategies", nargs="+", default=list(STRATEGIES), choices=list(STRATEGIES))
    parser.add_argument("--cells", type=int, nargs="+", default=None, metavar="PURSUERS",
                        help="the V' = R' = 1 cells by pursuer count (0: the default cell); all six by default")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--work", type=Path, default=ROOT / "outputs" / "benchmark")
    parser.add_argument("--reuse", type=Path, default=ROOT / "outputs" / "reproduce")
    parser.add_argument("--bank", choices=("test", "tuning"), default="test",
                        help="the episodes played: the test bank's (the benchmark) or the tuning bank's (choosing "
                             "between methods: --out defaults to results/benchmark/tuning)")
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--train-override", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--no-train", action="store_true", help="play only the runs that exist")
    parser.add_argument("--report-only", action="store_true")
    parser.add_argument("--replay", action="store_true",
                        help="play again what outcomes.json holds of the selection and say whether every escape and "
                             "capture is the same (a run trained again, a changed simulator); writes nothing")
    args = parser.parse_args(argv)
    args.rows = default_rows(args.bank) if args.rows is None else args.rows
    args.cells = CELLS if args.cells is None else [DEFAULT_CELL if m == 0 else (1.0, 1.0, m) for m in args.cells]
    if args.out is None:
        args.out = ROOT / "results" / "benchmark" / ("" if args.bank == "test" else "tuning")
    args.work, args.out, args.reuse = args.work.resolve(), args.out.resolve(), args.reuse.resolve()
    path = args.out / "outcomes.json"
    outcomes = json.loads(path.read_text()) if path.is_file() else {}
    if args.replay:
        replayed, differing = replay(args, outcomes)
        raise SystemExit(f"{len(differing)} differing: {', '.join(differing)}" if differing else 0 if replayed else
                         "nothing to replay: no recorded outcome of --episodes episodes among the runs selected")
    if not args.report_only:
        if not args.no_train:
            run_steps(trainings(args), args.jobs, runner(ROOT))
        todo = to_play(args, outcomes)
        print(f"{len(todo)} (row, seed, strategy, cell) to play", flush=True)
        code = code_version(ROOT)
        for _, (name, record) in in_processes(play, [(args, *item, code) for item in todo], args.jobs):
            outcomes = {**(json.loads(path.read_text()) if path.is_file() else {}), name: record}  # another run's too
            args.out.mkdir(parents=True, exist_ok=True)
            write_json(dict(sorted(outcomes.items())), path)
            print(f"{name}: {record['seconds']} s", flush=True)
    report(args, outcomes)
    print((args.out / "benchmark.md").read_text())


if __name__ == "__main__":
    main()
