"""The paper's Table 1 (copied into ``cep/reference/`` from the project's shared reference): the grid a
training run can sample its cells from, and the numbers the report compares with."""

from __future__ import annotations

import csv
from pathlib import Path

REFERENCE = Path(__file__).resolve().parents[1] / "reference"
Cell = tuple[float, float, int]


def paper_table1() -> dict[Cell, dict]:
    """The paper's Table 1: (V', R', m) -> {"escape_pct", "escape_time"}, in the paper's order."""
    with open(REFERENCE / "table1_paper.csv") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        return {(float(r["speed_ratio"]), float(r["sensing_ratio"]), int(r["pursuers"])):
                {"escape_pct": float(r["escape_pct"]), "escape_time": float(r["escape_time"])} for r in rows}
