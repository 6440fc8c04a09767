"""How every benchmark of scripts/benchmarks/ reports: the JSON printed and, with ``--out``, written (the machine it
ran on, with its load since the machine is shared: :func:`cep.runs.scheduler.machine`)."""

from __future__ import annotations

import json
from pathlib import Path


def emit(report: dict, out: Path | None) -> None:
    """``report`` as indented JSON on stdout and, when ``out`` is given, in that file (its folder made)."""
    text = json.dumps(report, indent=2)
    print(text)
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text + "\n")
