"""Run records on disk: csv tables of rows (episodes, evaluations) read back with their types, and json files and
models written atomically."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Sequence


def write_rows(rows: Sequence[dict], path: str | Path, first_fields: Sequence[str] = ()) -> None:
    """``rows`` (dicts sharing their first row's keys) as a csv; ``first_fields`` lead the columns.

    Written through a temporary file renamed into place: a reader sees the old table or the new one, whole.
    """
    if not rows:
        return
    path = Path(path)
    fields = list(first_fields) + [k for k in rows[0] if k not in first_fields]
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)


def read_rows(path: str | Path) -> list[dict]:
    """Rows of a csv written by :func:`write_rows`, with bools and numbers parsed (empty cells dropped)."""
    def parse(v: str):
        if v in ("True", "False"):
            return v == "True"
        try:
            return int(v)
        except ValueError:
            try:
                return float(v)
            except ValueError:
                return v

    with open(path) as f:
        # a short row (a truncated file) lacks cells: they are dropped like empty ones, never parsed as None
        return [{k: parse(v) for k, v in row.items() if v not in ("", None) and k is not None}
                for row in csv.DictReader(f)]


def write_json(data, path: str | Path) -> Path:
    """``data`` as indented json, through a temporary file renamed into place: a reader sees all of it or none."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)
    return path


def save_model(model, path: str | Path) -> Path:
    """An SB3 ``model`` saved as ``path`` (a ``.zip``), through a temporary file renamed into place: a crash leaves the
    previous file, never half of the new one."""
    path = Path(path)
    tmp = path.with_name(path.stem + ".tmp.zip")  # SB3 appends .zip to a name without it
    model.save(tmp)
    os.replace(tmp, path)
    return path
