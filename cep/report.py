"""Tables of our results beside the paper's: Table 1 from evaluation sweeps, shortfalls named.

The paper's numbers are copied into ``cep/reference/`` (from the project's shared reference).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

REFERENCE = Path(__file__).resolve().parent / "reference"
RATIO_ROWS = [(1.0, 1.0), (1.0, 2.0), (1.5, 1.5), (2.0, 1.0), (2.0, 2.0)]
PURSUERS = [10, 20, 30, 40, 50]
Cell = tuple[float, float, int]


def paper_table1() -> dict[Cell, dict]:
    """The paper's Table 1: (V', R', m) -> {"escape_pct", "escape_time"}."""
    with open(REFERENCE / "table1_paper.csv") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        return {(float(r["speed_ratio"]), float(r["sensing_ratio"]), int(r["pursuers"])):
                {"escape_pct": float(r["escape_pct"]), "escape_time": float(r["escape_time"])} for r in rows}


def collect_cells(sweep_dir: str | Path) -> dict[Cell, dict]:
    """Every ``evaluation.json`` under ``sweep_dir``, keyed by its cell."""
    cells = {}
    for path in sorted(Path(sweep_dir).glob("**/evaluation.json")):
        result = json.loads(path.read_text())
        c = result["cell"]
        cells[(float(c["speed_ratio"]), float(c["sensing_ratio"]), int(c["pursuers"]))] = result
    return cells


def table1_rows(results: dict[str, dict[Cell, dict]]) -> list[dict]:
    """Long-form rows: one per (agent, cell), our figures beside the paper's SR2L figures."""
    paper = paper_table1()
    rows = []
    for agent, cells in results.items():
        for (v, r, m), ref in paper.items():
            row = {"agent": agent, "speed_ratio": v, "sensing_ratio": r, "pursuers": m,
                   "paper_sr2l_escape_pct": ref["escape_pct"], "paper_sr2l_escape_time": ref["escape_time"]}
            result = cells.get((v, r, m))
            if result is not None:
                met = result["metrics"]
                row.update({"escape_pct": round(100 * met["escape_rate"], 1),
                            "escape_pct_ci95": [round(100 * x, 1) for x in met["escape_rate_ci95"]],
                            "capture_pct": round(100 * met["capture_rate"], 1),
                            "timeout_pct": round(100 * met["timeout_rate"], 1),
                            "escape_time": None if met["mean_escape_steps"] is None
                            else round(met["mean_escape_steps"], 1),
                            "reward_per_step": round(met["mean_reward_per_step"], 4),
                            "episodes": met["episodes"]})
            rows.append(row)
    return rows


def shortfalls(rows: list[dict], agent: str = "sr2l", versus: str = "pfm") -> list[str]:
    """Each cell where ``agent``'s escape rate is below the paper's, or below ``versus``'s, named."""
    ours = {(r["speed_ratio"], r["sensing_ratio"], r["pursuers"]): r for r in rows if r["agent"] == agent}
    other = {(r["speed_ratio"], r["sensing_ratio"], r["pursuers"]): r for r in rows if r["agent"] == versus}
    notes = []
    for key, row in ours.items():
        if "escape_pct" not in row:
            notes.append(f"V'={key[0]:g}, R'={key[1]:g}, {key[2]} pursuers: not evaluated")
            continue
        lo, hi = row["escape_pct_ci95"]
        if row["escape_pct"] < row["paper_sr2l_escape_pct"]:
            notes.append(f"V'={key[0]:g}, R'={key[1]:g}, {key[2]} pursuers: {agent} {row['escape_pct']}% "
                         f"(95% CI {lo}-{hi}) < paper {row['paper_sr2l_escape_pct']:g}%")
        o = other.get(key)
        if o and "escape_pct" in o and row["escape_pct"] < o["escape_pct"]:
            notes.append(f"V'={key[0]:g}, R'={key[1]:g}, {key[2]} pursuers: {agent} {row['escape_pct']}% "
                         f"< {versus} {o['escape_pct']}%")
    return notes


def write_table1(rows: list[dict], out_dir: str | Path) -> tuple[Path, Path]:
    """``table1.csv`` (long form) and ``table1.md`` (the paper's layout, ours / paper in each cell)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fields = ["agent", "speed_ratio", "sensing_ratio", "pursuers", "escape_pct", "escape_pct_ci95",
              "paper_sr2l_escape_pct", "escape_time", "paper_sr2l_escape_time", "capture_pct", "timeout_pct",
              "reward_per_step", "episodes"]
    csv_path = out_dir / "table1.csv"
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({**row, "escape_pct_ci95": "-".join(map(str, row.get("escape_pct_ci95", [])))})
    lines = ["# Table 1: escape % and mean escape time (steps), ours / the paper's SR2L", ""]
    for agent in dict.fromkeys(r["agent"] for r in rows):
        by_cell = {(r["speed_ratio"], r["sensing_ratio"], r["pursuers"]): r for r in rows if r["agent"] == agent}
        lines += [f"## {agent.upper()}", "",
                  "| V', R' | " + " | ".join(f"{m}: % | {m}: time" for m in PURSUERS) + " |",
                  "|---|" + "---|---|" * len(PURSUERS)]
        for v, r in RATIO_ROWS:
            cells = []
            for m in PURSUERS:
                row = by_cell[(v, r, m)]
                pct = "-" if "escape_pct" not in row else f"{row['escape_pct']:g}"
                t = "-" if row.get("escape_time") is None else f"{row['escape_time']:g}"
                cells += [f"{pct} / {row['paper_sr2l_escape_pct']:g}", f"{t} / {row['paper_sr2l_escape_time']:g}"]
            lines.append(f"| {v:g}, {r:g} | " + " | ".join(cells) + " |")
        lines.append("")
    agents = {r["agent"] for r in rows}
    if "sr2l" in agents:
        notes = shortfalls(rows, "sr2l", "pfm") if "pfm" in agents else shortfalls(rows, "sr2l", "")
        lines += ["## Where our SR2L falls short (of the paper, or of our PFM)", ""]
        lines += [f"- {n}" for n in notes] or ["- nowhere"]
        lines.append("")
    md_path = out_dir / "table1.md"
    md_path.write_text("\n".join(lines))
    return csv_path, md_path


def convergence_episode(values, window: int = 50, tolerance: float = 0.1) -> int | None:
    """The first episode whose trailing ``window``-episode mean comes within ``tolerance`` (relative) of the
    plateau, the mean of the last 20% of episodes; None when the run is shorter than two windows.

    Works for rewards (negative, higher is better) and rates alike: "within" means ``|mean - plateau| <=
    tolerance * |plateau|`` or better than the plateau.
    """
    from cep.plots import moving_average

    values = list(values)
    if len(values) < 2 * window:
        return None
    plateau = sum(values[-max(1, len(values) // 5):]) / max(1, len(values) // 5)
    smooth = moving_average(values, window)
    for k in range(window - 1, len(values)):
        if smooth[k] >= plateau - tolerance * abs(plateau):
            return k + 1
    return None


def first_episode_reaching(evals: list[dict], level: float, key: str = "escape_rate") -> int | None:
    """The first evaluated training episode whose actor-alone ``key`` is at least ``level``."""
    for row in evals:
        if row[key] >= level:
            return int(row["episode"])
    return None
