"""What every benchmark of scripts/benchmarks/ records and how it reports: the machine it ran on (with its load,
since the machine is shared) and the JSON printed and, with ``--out``, written."""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path


def machine() -> dict:
    return {"node": platform.node(), "python": platform.python_version(),
            "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
            "load_average_1_5_15_min": [round(x, 2) for x in os.getloadavg()]}


def emit(report: dict, out: Path | None) -> None:
    """``report`` as indented JSON on stdout and, when ``out`` is given, in that file (its folder made)."""
    text = json.dumps(report, indent=2)
    print(text)
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text + "\n")
