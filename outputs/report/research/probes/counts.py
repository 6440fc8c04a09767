"""Counts of a Table 1 sweep folder (any policy) against the paper and the committed PFM. counts.py LABEL=DIR ..."""
import json, sys
from cep.analysis.report import collect_cells, table1_rows, table1_counts
pfm = collect_cells("outputs/reproduce/table1/pfm")
for arg in sys.argv[1:]:
    label, d = arg.split("=")
    cells = collect_cells(d)
    rows = table1_rows({"x": cells, "pfm": pfm})
    c = table1_counts(rows, "x")
    ours = [r for r in rows if r["agent"] == "x" and "escape_pct" in r]
    mean = sum(r["escape_pct"] for r in ours) / max(len(ours), 1)
    dflt = [r for r in ours if (r["speed_ratio"], r["sensing_ratio"], r["pursuers"]) == (1.5, 1.5, 30)]
    print(label, json.dumps(c), f"mean escape {mean:.1f}", "default cell:", dflt and (dflt[0]["escape_pct"], dflt[0]["escape_time"], dflt[0]["reward_per_step"], dflt[0]["takeover_pct"]))
    print("   ", " ".join(f"{r['speed_ratio']:g},{r['sensing_ratio']:g},{r['pursuers']}:{r['escape_pct']}" for r in ours))
