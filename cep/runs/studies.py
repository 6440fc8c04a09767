"""How the studies of scripts/studies/ run: the cells they play, a plan of training and evaluation steps that skips
finished work and resumes interrupted trainings, their common options, and the runner (:mod:`cep.runs.scheduler`'s
steps, from the repository root). A study script holds what the study is: its rows, seeds and report.

Every study plays the default cell and the five cells V' = R' = 1 (where PFM is weakest) on the test bank, each
policy on the same episodes, so any two of its rows pair episode by episode.
"""

from __future__ import annotations

import argparse
import json
from functools import partial
from pathlib import Path
from typing import Callable

from cep.runs.checkpoints import latest_checkpoint
from cep.runs.config_error import ConfigError
from cep.runs.paper import DEFAULT_CELL, DURING_TRAINING, Cell
from cep.runs.scheduler import Step, command, run_command, run_steps

CELLS: list[Cell] = [DEFAULT_CELL, (1.0, 1.0, 10), (1.0, 1.0, 20), (1.0, 1.0, 30), (1.0, 1.0, 40), (1.0, 1.0, 50)]


def cell_folder(cell: Cell) -> str:
    """A cell's folder and key in the studies' files: ``V1.0_R1.0_m50``."""
    v, r, m = cell
    return f"V{v}_R{r}_m{m}"


class Plan:
    """The study's steps not yet done (a re-run skips each whose files exist), the trainings first."""

    def __init__(self):
        self.trainings: list[Step] = []
        self.evaluations: list[Step] = []

    def train(self, name: str, folder: Path, overrides: list[str], after: tuple = (),
              bank: str = "test") -> tuple[str, ...]:
        """``cep.train`` into ``folder`` with the reproduction's settings (its convergence probes, on ``bank``),
        or its resumption from the newest complete checkpoint; what a step that needs the run waits for."""
        if (folder / "metrics.json").is_file():
            return ()
        train = command("cep.train", *overrides, *DURING_TRAINING, f"eval.bank={bank}", "train.progress_bar=false",
                        f"hydra.run.dir={folder}")
        self.trainings.append(Step(name, resumed(folder) or train, after))
        return (name,)

    def evaluate(self, name: str, chosen: list[str], folder: Path, episodes: int, after: tuple = (),
                 bank: str = "test") -> None:
        """The study's cells for the policy of ``chosen`` into ``folder/<cell>`` on ``bank``: one multirun for the
        five V' = R' = 1 cells, one for the default cell."""
        common = [f"eval.bank={bank}", f"eval.episodes={episodes}", "hydra/launcher=basic", f"hydra.sweep.dir={folder}",
                  "hydra.sweep.subdir=V${speed_ratio}_R${sensing_ratio}_m${pursuers}"]
        for k, cells in enumerate((["pursuers=10,20,30,40,50", "ratios=v1_r1"], ["pursuers=30", "ratios=v15_r15"])):
            made = [folder / cell_folder(c) / "evaluation.json" for c in (CELLS[1:] if k == 0 else CELLS[:1])]
            if not all(evaluated(path, episodes, bank) for path in made):
                self.evaluations.append(Step(f"{name}_{k}", command("cep.evaluate", "-m", *chosen, *cells, *common),
                                             after))

    def steps(self) -> list[Step]:
        return self.trainings + self.evaluations


def evaluated(path: Path, episodes: int, bank: str = "test") -> bool:
    """Whether ``path`` is a finished evaluation of ``episodes`` episodes on ``bank`` (another count or bank is played
    again)."""
    try:
        found = json.loads(path.read_text())["seed_bank"]
    except (FileNotFoundError, json.JSONDecodeError, KeyError):
        return False
    return found.get("name") == bank and found.get("episodes") == episodes


def resumed(folder: Path) -> list[str] | None:
    """The command that continues an interrupted training, if it left a complete checkpoint."""
    try:
        latest_checkpoint(folder)
    except ConfigError:
        return None
    return command("cep.train", f"resume={folder}")


def runner(root: Path) -> Callable[[list[str]], float]:
    """What runs a study's step: its command from the repository ``root``, raising on failure; its wall seconds."""
    return partial(run_command, cwd=root)


def study_arguments(doc: str, root: Path, name: str, out: str, reuse_help: str) -> argparse.ArgumentParser:
    """The options every study takes (a study adds its own): seeds, episodes a cell, jobs, its work folder (under
    ``root``/outputs/studies) and results folder (``root``/results), the reproduction's folder to reuse, overrides
    of every training, report only."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--work", type=Path, default=root / "outputs" / "studies" / name)
    parser.add_argument("--out", type=Path, default=root / "results" / out)
    parser.add_argument("--reuse", type=Path, default=root / "outputs" / "reproduce", help=reuse_help)
    parser.add_argument("--train-override", nargs="*", default=[], metavar="KEY=VALUE",
                        help="overrides for every training, e.g. train.episodes=10 for a quick try")
    parser.add_argument("--report-only", action="store_true")
    return parser


def run_study(args, root: Path, plan: Callable, report: Callable, page: str) -> None:
    """Run the steps of ``plan(args)`` not yet done (unless --report-only) from ``root``, then write the report and
    print its page."""
    args.work, args.out = args.work.resolve(), args.out.resolve()
    args.reuse = args.reuse.resolve() if args.reuse and args.reuse.exists() else None
    if not args.report_only:
        run_steps(plan(args).steps(), args.jobs, runner(root))
    report(args)
    print((args.out / page).read_text())
