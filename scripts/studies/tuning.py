"""The planners' parameters, chosen on the tuning bank: PFM's boundary gain k_b over Table 1, and the heading
search's headings, steps and margin in the cells where PFM is weakest and strongest; writes results/tuning/.

    python scripts/studies/tuning.py                     # ~30 min on one core
    python scripts/studies/tuning.py --episodes 50 --out outputs/tuning_try

Each planner alone, every candidate on the same tuning-bank episodes of a cell (``eval.bank=tuning``); PFM's k_p is
1 throughout (only k_b / k_p matters). The defaults of conf/planner/ are the rows marked as such.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from cep.agents.planner import HeadingSearch, PotentialField
from cep.agents.policies import PlannerPolicy
from cep.analysis.report import markdown_table
from cep.runs.paper import paper_table1
from cep.runs.banks import NAMED
from cep.runs.config import EvaluateRun
from cep.runs.start_up import check_environment
from cep.runs.episodes import run_episodes, seed_bank
from cep.runs.evaluate import summarise

ROOT = Path(__file__).resolve().parents[2]
GAINS = [0.3, 1.0, 3.0, 10.0, 30.0, 100.0]
SEARCHES = {"16 headings, 5 steps, margin 3": HeadingSearch(16, 5, margin=3.0),
            "16 headings, 5 steps, margin 5": HeadingSearch(16, 5, margin=5.0),
            "16 headings, 3 steps, margin 3": HeadingSearch(16, 3, margin=3.0),
            "16 headings, 8 steps, margin 3": HeadingSearch(16, 8, margin=3.0),
            "32 headings, 5 steps, margin 3": HeadingSearch(32, 5, margin=3.0)}
SEARCH_CELLS = [(1.0, 1.0, 50), (1.0, 1.0, 30), (1.0, 2.0, 50), (1.5, 1.5, 30), (2.0, 2.0, 50)]


def play(planner, cell: tuple, episodes: int) -> dict:
    v, r, m = cell
    kwargs = check_environment(replace(EvaluateRun(), pursuers=m, speed_ratio=v, sensing_ratio=r))
    start = time.perf_counter()
    found = summarise(run_episodes(kwargs, PlannerPolicy(planner), seed_bank(NAMED["tuning"], episodes)))
    return {"escape_pct": round(100 * found["escape_rate"], 2), "timeout_pct": round(100 * found["timeout_rate"], 2),
            "escape_steps": found["mean_escape_steps"] and round(found["mean_escape_steps"], 1),
            "wall_s": round(time.perf_counter() - start, 1)}


def mean(values) -> float:
    values = [v for v in values if v is not None]
    return round(sum(values) / len(values), 2) if values else None


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "tuning")
    args = parser.parse_args(argv)
    table1 = sorted(paper_table1())
    gains = {}
    for k_b in GAINS:
        cells = {f"{v:g},{r:g},{m}": play(PotentialField(k_b=k_b), (v, r, m), args.episodes) for v, r, m in table1}
        gains[k_b] = cells
        print(f"k_b={k_b:g}:", mean(c["escape_pct"] for c in cells.values()), flush=True)
    searches = {}
    for label, planner in {"pfm (k_b = 10)": PotentialField(), **SEARCHES}.items():
        searches[label] = {f"{v:g},{r:g},{m}": play(planner, (v, r, m), args.episodes) for v, r, m in SEARCH_CELLS}
        print(label, {c: s["escape_pct"] for c, s in searches[label].items()}, flush=True)
    default_kb, default_search = PotentialField().k_b, HeadingSearch()
    lines = ["# The planners' parameters, on the tuning bank", "",
             f"## PFM's boundary gain (k_p = 1): all 25 Table 1 cells, {args.episodes} tuning-bank episodes a cell", "",
             *markdown_table(["k_b", "mean escape %", "lowest cell escape %", "mean time-out %",
                              "mean escape time (steps)"],
                             [[f"{k:g}" + (" (default)" if k == default_kb else ""),
                               mean(c["escape_pct"] for c in cells.values()),
                               min(c["escape_pct"] for c in cells.values()),
                               mean(c["timeout_pct"] for c in cells.values()),
                               mean(c["escape_steps"] for c in cells.values())] for k, cells in gains.items()]),
             "", f"## The heading search: escape % (mean escape time in steps), {args.episodes} tuning-bank episodes "
             "a cell", "",
             *markdown_table(["planner", *[f"V'={v:g}, R'={r:g}, {m}" for v, r, m in SEARCH_CELLS]],
                             [[label + (" (default)" if SEARCHES.get(label) == default_search else ""),
                               *[f"{c['escape_pct']:g} ({c['escape_steps']})" for c in cells.values()]]
                              for label, cells in searches.items()])]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "tuning.md").write_text("\n".join(lines) + "\n")
    (args.out / "tuning.json").write_text(json.dumps({"episodes": args.episodes, "bank": "tuning",
                                                      "pfm_k_b": {f"{k:g}": c for k, c in gains.items()},
                                                      "search": searches}, indent=2) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
