"""Probe: summarise a PFM gain sweep (one folder per k_b): mean escape over the 25 cells, time, outcomes. SWEEP_DIR"""
import json, sys
from pathlib import Path
import numpy as np
from cep.analysis.report import collect_cells
from cep.runs.paper import paper_table1
root = Path(sys.argv[1]); paper = paper_table1()
for d in sorted(root.glob("kb*"), key=lambda p: float(p.name[2:])):
    cells = collect_cells(d)
    esc = {c: v["metrics"]["escape_rate"] for c, v in cells.items()}
    tim = {c: v["metrics"]["mean_escape_steps"] for c, v in cells.items()}
    meets = sum(round(100 * esc[c]) >= paper[c]["escape_pct"] for c in esc) if all(c in paper for c in esc) else None
    print(d.name, len(cells), "cells: mean escape %.2f%%, min %.1f%%, mean time %.1f, timeouts %.2f%%, captures %.2f%%" % (
        100 * np.mean(list(esc.values())), 100 * min(esc.values()), np.mean(list(tim.values())),
        100 * np.mean([v["metrics"]["timeout_rate"] for v in cells.values()]), 100 * np.mean([v["metrics"]["capture_rate"] for v in cells.values()])))
    print("   ", " ".join(f"{c[0]:g},{c[1]:g},{c[2]}:{100 * esc[c]:.1f}" for c in sorted(esc)))
