"""Tables from research/results/*.json (markdown on stdout).

    python research/report.py q1 SEED_JSON... --pfm research/results/q1_pfm_all500.json
    python research/report.py screen RESULT_JSON... --pfm PFM_JSON
    python research/report.py cells RESULT_JSON... --pfm PFM_JSON [--policy actor]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from research import lh as L  # noqa: E402

PAPER = {}
with open("/work/shared/reference/table1.csv") as f:
    for row in csv.DictReader(line for line in f if not line.startswith("#")):
        PAPER[(float(row["speed_ratio"]), float(row["sensing_ratio"]), int(row["pursuers"]))] = (
            float(row["escape_pct"]), float(row["escape_time"]))


def key(cell):
    v, r, m = cell
    return (float(v), float(r), int(m))


def load(path):
    return json.loads(Path(path).read_text())


def ge_paper(m, cell):
    """Ours >= the paper's at its precision: round(ours %) >= paper, or the paper's value inside our 95% CI."""
    p = PAPER[key(cell)][0]
    lo, hi = m["escape_rate_ci95"]
    return round(100 * m["escape_rate"]) >= p or (100 * lo <= p <= 100 * hi)


def time_ok(m, cell):
    t = m["mean_escape_steps"]
    return t is not None and t <= PAPER[key(cell)][1]


def fmt_t(t):
    return "-" if t is None else f"{t:.1f}"


def q1(paths, pfm_path):
    pfm = load(pfm_path)["policies"]["pfm"]
    summary = []
    for path in paths:
        res = load(path)
        name = Path(path).stem
        print(f"\n#### {name}\n")
        print("| cell V',R',m | policy | escape % (95% CI) | capture % | time-out % | escape time | reward/step "
              "| take-over | paper % / time | >=paper | >=PFM | time<=paper |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        counts = {"paper": 0, "pfm": 0, "time": 0}
        actor_counts = {"paper": 0, "pfm": 0, "time": 0}
        fails = []
        for cell in L.ALL_CELLS:
            cn = L.cell_name(cell)
            p = pfm[cn]
            pe, pt = PAPER[key(cell)]
            for pol in ("deployed", "actor", "pfm"):
                m = p if pol == "pfm" else res["policies"][pol][cn]
                lo, hi = m["escape_rate_ci95"]
                a, b, c = ge_paper(m, cell), m["escape_rate"] >= p["escape_rate"], time_ok(m, cell)
                if pol == "deployed":
                    counts["paper"] += a; counts["pfm"] += b; counts["time"] += c
                    if not (a and b and c):
                        fails.append((cell, m, a, b, c, p))
                if pol == "actor":
                    actor_counts["paper"] += a; actor_counts["pfm"] += b; actor_counts["time"] += c
                tk = f"{100 * m['takeover_rate']:.1f}%" if "takeover_rate" in m else "-"
                print(f"| {cell[0]:g},{cell[1]:g},{cell[2]} | {pol} | {100 * m['escape_rate']:.1f} "
                      f"({100 * lo:.1f}-{100 * hi:.1f}) | {100 * m['capture_rate']:.1f} | {100 * m['timeout_rate']:.1f} "
                      f"| {fmt_t(m['mean_escape_steps'])} | {m['mean_reward_per_step']:.3f} | {tk} | {pe:g} / {pt:g} "
                      f"| {'y' if a else 'n'} | {'y' if b or pol == 'pfm' else 'n'} | {'y' if c else 'n'} |")
        summary.append((name, counts, actor_counts, fails))
    print("\n#### counts (of 25 cells)\n")
    print("| run | deployed >= paper | deployed >= PFM | deployed time <= paper | actor >= paper | actor >= PFM | actor time <= paper |")
    print("|---|---|---|---|---|---|---|")
    for name, c, ac, _ in summary:
        print(f"| {name} | {c['paper']} | {c['pfm']} | {c['time']} | {ac['paper']} | {ac['pfm']} | {ac['time']} |")
    print("\n#### deployed: failing cells\n")
    for name, _, _, fails in summary:
        print(f"- **{name}**: " + "; ".join(
            f"{c[0]:g},{c[1]:g},{c[2]}: {100 * m['escape_rate']:.1f}% (paper {PAPER[key(c)][0]:g}, PFM "
            f"{100 * p['escape_rate']:.1f}) capture {100 * m['capture_rate']:.1f} / time-out {100 * m['timeout_rate']:.1f}, "
            f"t {fmt_t(m['mean_escape_steps'])} vs {PAPER[key(c)][1]:g} [{'' if a else 'paper '}{'' if b else 'PFM '}{'' if t else 'time'}]"
            for c, m, a, b, t, p in fails))


def screen(paths, pfm_path):
    pfm = load(pfm_path)["policies"]["pfm"]
    cells = L.SCREEN_CELLS
    head = " | ".join(f"{c[0]:g},{c[1]:g},{c[2]}" for c in cells)
    print(f"| run | policy | {head} | mean | steps/s | env steps | episodes | wall s |")
    print("|---|---|" + "---|" * (len(cells) + 5))
    print(f"| PFM | - | " + " | ".join(f"{100 * pfm[L.cell_name(c)]['escape_rate']:.1f}" for c in cells)
          + f" | {sum(100 * pfm[L.cell_name(c)]['escape_rate'] for c in cells) / len(cells):.1f} | | | | |")
    for path in paths:
        res = load(path)
        tr = res.get("train", {})
        for pol, cellres in res["policies"].items():
            vals = [cellres[L.cell_name(c)] for c in cells]
            esc = " | ".join(f"{100 * v['escape_rate']:.1f} (c{100 * v['capture_rate']:.0f}/t{100 * v['timeout_rate']:.0f})"
                             for v in vals)
            mean = sum(100 * v["escape_rate"] for v in vals) / len(vals)
            print(f"| {res.get('run', Path(path).stem)} | {pol} | {esc} | {mean:.1f} | {tr.get('steps_per_s', '')} "
                  f"| {tr.get('num_timesteps', '')} | {tr.get('episodes', '')} | {tr.get('train_wall_s', '')} |")


def cells(paths, pfm_path, policy):
    pfm = load(pfm_path)["policies"]["pfm"]
    for path in paths:
        res = load(path)["policies"][policy]
        n_ge = n_ci = 0
        print(f"\n#### {Path(path).stem} ({policy}) vs PFM\n")
        print("| V',R' | " + " | ".join(str(m) for m in L.PURSUERS) + " |")
        print("|---|" + "---|" * len(L.PURSUERS))
        for v, r in L.RATIOS:
            row = []
            for m in L.PURSUERS:
                cn = L.cell_name((v, r, m))
                o, p = res[cn], pfm[cn]
                ge = o["escape_rate"] >= p["escape_rate"]
                lo, hi = o["escape_rate_ci95"]
                ci = ge or lo <= p["escape_rate"] <= hi
                n_ge += ge
                n_ci += ci
                row.append(f"{100 * o['escape_rate']:.1f} / {100 * p['escape_rate']:.1f}{' ✓' if ge else ''}")
            print(f"| {v:g},{r:g} | " + " | ".join(row) + " |")
        print(f"\n>= PFM: {n_ge}/25; PFM inside our 95% CI or below: {n_ci}/25")


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["q1", "screen", "cells"])
    ap.add_argument("paths", nargs="+")
    ap.add_argument("--pfm", required=True)
    ap.add_argument("--policy", default="actor")
    a = ap.parse_args()
    {"q1": lambda: q1(a.paths, a.pfm), "screen": lambda: screen(a.paths, a.pfm),
     "cells": lambda: cells(a.paths, a.pfm, a.policy)}[a.what]()
