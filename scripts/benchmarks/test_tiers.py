"""Benchmark the test tiers: the wall time of each, as the README gives them; prints JSON.

    python scripts/benchmarks/test_tiers.py --out results/speed/test_tiers.json

Runs one after the other, from the repository root, with the repository's own pytest settings (pyproject.toml:
``-n auto --dist worksteal``): the quick tier ``python -m pytest -m "not slow"``, the same in one process (``-n 0``,
the side-by-side figure of what the workers buy) and the full suite ``python -m pytest`` (what CI runs). The
targets: the quick tier under 2 minutes, the full suite under 10. A tier that fails is reported with its exit
status, and its time does not meet a target.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from bench_output import emit

from cep.runs.scheduler import machine

from cep.runs.records import code_version

ROOT = Path(__file__).resolve().parents[2]
TIERS = {"quick": ["-m", "not slow"], "quick_one_process": ["-m", "not slow", "-n", "0"], "full": []}
TARGETS_S = {"quick": 120, "full": 600}


def timed(arguments: list[str]) -> dict:
    """One pytest run: its wall seconds, exit status and summary line."""
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", *arguments], cwd=ROOT,
                         capture_output=True, text=True)
    lines = run.stdout.strip().splitlines()
    return {"wall_s": round(time.perf_counter() - start, 1), "exit_status": run.returncode,
            "summary": lines[-1] if lines else ""}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, help="also write the JSON here")
    args = parser.parse_args()
    report = {"machine": machine(), "commit": code_version(ROOT),
              "tiers": {name: timed(a) for name, a in TIERS.items()}}
    report["machine_after"] = machine()
    report["targets"] = {name: {"measured_s": report["tiers"][name]["wall_s"], "target_s": f"< {limit}",
                                "met": report["tiers"][name]["exit_status"] == 0
                                and report["tiers"][name]["wall_s"] < limit}
                         for name, limit in TARGETS_S.items()}
    emit(report, args.out)


if __name__ == "__main__":
    main()
