"""What the studies of scripts/studies/ share: the cells they play, the commands that train and evaluate, a plan
of steps that skips finished work, and the figures read back from their folders.

Every study plays the default cell and the five cells V' = R' = 1 (where PFM is weakest) on the test bank, each
policy on the same episodes, so any two of its rows pair episode by episode.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cep.analysis.convergence import DURING_TRAINING
from cep.analysis.significance import VERDICTS
from cep.analysis.report import cell_key, collect_cells, convergence_episode, table1_rows
from cep.runs.checkpoints import latest_checkpoint
from cep.runs.config import ConfigError
from cep.runs.paper import DEFAULT_CELL
from cep.runs.records import read_rows
from cep.runs.scheduler import Step, command, run_command, run_steps

ROOT = Path(__file__).resolve().parents[2]
CELLS = [DEFAULT_CELL, (1.0, 1.0, 10), (1.0, 1.0, 20), (1.0, 1.0, 30), (1.0, 1.0, 40), (1.0, 1.0, 50)]


cep = command  # a step's command: python -m <args>


def run(cmd: list[str]) -> float:
    """Run one command from the repository root; its wall seconds."""
    return run_command(cmd, ROOT)


def cell_folder(cell: tuple) -> str:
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
        command = cep("cep.train", *overrides, *DURING_TRAINING, f"eval.bank={bank}", "train.progress_bar=false",
                      f"hydra.run.dir={folder}")
        self.trainings.append(Step(name, resumed(folder) or command, after))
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
                self.evaluations.append(Step(f"{name}_{k}", cep("cep.evaluate", "-m", *chosen, *cells, *common),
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
    return cep("cep.train", f"resume={folder}")


def rows_of(folder: Path, label: str, seed: int | None = None) -> list[dict]:
    """The study's cells evaluated in ``folder`` (its ``<cell>/evaluation.json``), as report rows."""
    return [r for r in table1_rows({label: collect_cells(folder)}, seed) if cell_key(r) in CELLS]


def cell_name(row: dict) -> str:
    v, r, m = cell_key(row)
    return f"V'={v:g}, R'={r:g}, {m} pursuers"


def mean_escape(rows: list[dict]) -> float | None:
    """The mean escape % over the study's cells; None until every cell is evaluated (a part would mislead)."""
    found = [r["escape_pct"] for r in rows if "escape_pct" in r]
    return round(sum(found) / len(found), 2) if len(found) == len(CELLS) else None


def plateau(run: Path) -> int | None:
    """Fig. 5's metric: the episode at which the run's training reward per step reaches its plateau."""
    path = run / "episodes.csv"
    return convergence_episode([r["reward_per_step"] for r in read_rows(path)]) if path.is_file() else None


def verdict_counts(rows: list[dict], baseline: str) -> dict[str, int]:
    """How many of ``rows`` are strictly above, tied with, strictly below ``baseline`` (``report.add_paired``)."""
    found = [r.get(f"vs_{baseline}") for r in rows]
    return {v: found.count(v) for v in VERDICTS}


def per_seed(values) -> str:
    """One value per seed in order, "-" for a seed without one; "-" alone when no seed has one."""
    values = list(values)
    if all(v is None for v in values):
        return "-"
    return " / ".join("-" if v is None else f"{v:g}" for v in values)


def study_arguments(doc: str, name: str, out: str, reuse_help: str) -> argparse.ArgumentParser:
    """The options every study takes (a study adds its own): seeds, episodes a cell, jobs, its work and results
    folders, the reproduction's folder to reuse, overrides of every training, report only."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--work", type=Path, default=ROOT / "outputs" / "studies" / name)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / out)
    parser.add_argument("--reuse", type=Path, default=ROOT / "outputs" / "reproduce", help=reuse_help)
    parser.add_argument("--train-override", nargs="*", default=[], metavar="KEY=VALUE",
                        help="overrides for every training, e.g. train.episodes=10 for a quick try")
    parser.add_argument("--report-only", action="store_true")
    return parser


def run_study(args, plan, report, page: str) -> None:
    """Run the steps of ``plan(args)`` not yet done (unless --report-only), then write and print the report."""
    args.work, args.out = args.work.resolve(), args.out.resolve()
    args.reuse = args.reuse.resolve() if args.reuse and args.reuse.exists() else None
    if not args.report_only:
        run_steps(plan(args).steps(), args.jobs, run)
    report(args)
    print((args.out / page).read_text())
