"""What the studies' reports read back from their folders: a policy's cells as report rows, the mean over the
studies' cells, Fig. 5's plateau of a run, verdict counts and per-seed values (:mod:`cep.runs.studies` runs them)."""

from __future__ import annotations

from pathlib import Path

from cep.analysis.report import cell_key, collect_cells, convergence_episode, table1_rows
from cep.analysis.significance import VERDICTS
from cep.runs.records import read_rows
from cep.runs.studies import CELLS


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


def verdicts_against(rows: list[dict], baseline: str) -> dict[str, int]:
    """How many of ``rows`` are strictly above, tied with, strictly below ``baseline`` (``report.add_paired``)."""
    found = [r.get(f"vs_{baseline}") for r in rows]
    return {v: found.count(v) for v in VERDICTS}


def per_seed(values) -> str:
    """One value per seed in order, "-" for a seed without one; "-" alone when no seed has one."""
    values = list(values)
    if all(v is None for v in values):
        return "-"
    return " / ".join("-" if v is None else f"{v:g}" for v in values)
