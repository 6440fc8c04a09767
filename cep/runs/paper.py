"""The paper's Table 1 (copied into ``cep/reference/`` from the project's shared reference): the grid a
training run can sample its cells from, and the numbers the report compares with; the paper's default cell and the
convergence study's evaluations during training (its protocol)."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

REFERENCE = Path(__file__).resolve().parents[1] / "reference"
Cell = tuple[float, float, int]
#: the paper's default cell (V', R', m): where Figs. 3-5 and the convergence study play
DEFAULT_CELL: Cell = (1.5, 1.5, 30)
#: the convergence study's evaluations during training: the actor alone every 5 episodes on the first 100 seeds of
#: the evaluation bank (cep.train overrides; they change nothing the run learns)
DURING_TRAINING = ("train.eval_every=5", "train.eval_episodes=100")


def paper_table1() -> dict[Cell, dict]:
    """The paper's Table 1: (V', R', m) -> {"escape_pct", "escape_time"}, in the paper's order."""
    with open(REFERENCE / "table1_paper.csv") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        return {(float(r["speed_ratio"]), float(r["sensing_ratio"]), int(r["pursuers"])):
                {"escape_pct": float(r["escape_pct"]), "escape_time": float(r["escape_time"])} for r in rows}


def table1_cells(which: str) -> list[Cell]:
    """The (V', R', m) cells of ``train.cells``-style names: ``table1`` (all 25), ``table1_v1`` (the 10 with V' = 1,
    where pursuers are as fast as the evader), ``default`` (none: the run's own env)."""
    if which == "default":
        return []
    return [cell for cell in paper_table1() if which == "table1" or cell[0] == 1.0]


def cells_env_kwargs(cfg, which: str) -> list[dict]:
    """The env keywords of the run ``cfg`` (a :class:`cep.runs.config.Config`) in each of ``which``'s cells
    (:func:`table1_cells`); its own env alone for ``default``."""
    cells = table1_cells(which)
    if not cells:
        return [cfg.env_kwargs()]
    return [replace(cfg, pursuers=m, speed_ratio=v, sensing_ratio=r).env_kwargs() for v, r, m in cells]
