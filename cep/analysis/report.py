"""Tables of our results beside the paper's: Table 1, generalisation, ablations, convergence measures.

The paper's numbers are :func:`cep.runs.paper.paper_table1`; the Table 1 grid is the paper's table
itself. Every table goes through :func:`markdown_table`.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Iterable, Sequence

from cep.runs.paper import Cell, paper_table1
from cep.runs.stats import moving_average


def markdown_table(header: Sequence[str], rows: Iterable[Sequence]) -> list[str]:
    """A GitHub markdown table, as lines: the header, the rule, one line per row (cells as given, ``-`` for None)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join("-" if c is None else str(c) for c in row) + " |" for row in rows]
    return lines


def table1_grid() -> tuple[list[tuple[float, float]], list[int]]:
    """The paper's (V', R') rows and pursuer counts, in its order."""
    cells = list(paper_table1())
    return list(dict.fromkeys((v, r) for v, r, _ in cells)), sorted({m for _, _, m in cells})


def cell_of(result: dict) -> Cell:
    c = result["cell"]
    return float(c["speed_ratio"]), float(c["sensing_ratio"]), int(c["pursuers"])


def collect_cells(sweep_dir: str | Path) -> dict[Cell, dict]:
    """Every ``evaluation.json`` under ``sweep_dir``, keyed by its cell."""
    return {cell_of(result): result for result in collect_results(sweep_dir)}


def collect_results(sweep_dir: str | Path, name: str = "evaluation.json") -> list[dict]:
    """Every result file ``name`` under ``sweep_dir`` (sorted by path), each with its folder as ``"dir"``."""
    out = []
    for path in sorted(Path(sweep_dir).glob(f"**/{name}")):
        out.append({**json.loads(path.read_text()), "dir": str(path.parent)})
    return out


def metrics_row(metrics: dict) -> dict:
    """A result's metrics in the report's units: percentages and steps, rounded."""
    return {"escape_pct": round(100 * metrics["escape_rate"], 1),
            "escape_pct_ci95": [round(100 * x, 1) for x in metrics["escape_rate_ci95"]],
            "capture_pct": round(100 * metrics["capture_rate"], 1),
            "timeout_pct": round(100 * metrics["timeout_rate"], 1),
            "escape_time": None if metrics["mean_escape_steps"] is None else round(metrics["mean_escape_steps"], 1),
            "reward_per_step": round(metrics["mean_reward_per_step"], 4),
            "takeover_pct": None if metrics.get("mean_takeover_rate") is None
            else round(100 * metrics["mean_takeover_rate"], 1),
            "episodes": metrics["episodes"]}


def table1_rows(results: dict[str, dict[Cell, dict]], seed: int | None = None) -> list[dict]:
    """Long-form rows: one per (agent, cell), our figures beside the paper's SR2L figures; ``seed``: the training
    seed of these policies (None for the planner, or when not known)."""
    paper = paper_table1()
    rows = []
    for agent, cells in results.items():
        for (v, r, m), ref in paper.items():
            row = {"agent": agent, "seed": seed, "speed_ratio": v, "sensing_ratio": r, "pursuers": m,
                   "paper_sr2l_escape_pct": ref["escape_pct"], "paper_sr2l_escape_time": ref["escape_time"]}
            result = cells.get((v, r, m))
            if result is not None:
                row.update(metrics_row(result["metrics"]))
            rows.append(row)
    return rows


def _cell_name(key: Cell) -> str:
    return f"V'={key[0]:g}, R'={key[1]:g}, {key[2]} pursuers"


def meets_paper(row: dict) -> bool:
    """Ours at or above the paper's escape rate at the paper's precision: rounded to a whole percent, or the
    paper's value inside our 95% interval."""
    lo, hi = row["escape_pct_ci95"]
    whole = math.floor(row["escape_pct"] + 0.5 + 1e-9)  # half up, as a reader rounds (round() takes 96.5 to 96)
    return whole >= row["paper_sr2l_escape_pct"] or lo <= row["paper_sr2l_escape_pct"] <= hi


def shortfalls(rows: list[dict], agent: str = "sr2l", versus: str = "pfm") -> list[str]:
    """Each cell where ``agent`` falls short of the paper (:func:`meets_paper`), or of ``versus``'s escape rate."""
    ours = {(r["speed_ratio"], r["sensing_ratio"], r["pursuers"]): r for r in rows if r["agent"] == agent}
    other = {(r["speed_ratio"], r["sensing_ratio"], r["pursuers"]): r for r in rows if r["agent"] == versus}
    notes = []
    for key, row in ours.items():
        if "escape_pct" not in row:
            notes.append(f"{_cell_name(key)}: not evaluated")
            continue
        lo, hi = row["escape_pct_ci95"]
        if not meets_paper(row):
            notes.append(f"{_cell_name(key)}: {agent} {row['escape_pct']}% (95% CI {lo}-{hi}) "
                         f"< paper {row['paper_sr2l_escape_pct']:g}%")
        o = other.get(key)
        if o and "escape_pct" in o and row["escape_pct"] < o["escape_pct"]:
            notes.append(f"{_cell_name(key)}: {agent} {row['escape_pct']}% < {versus} {o['escape_pct']}%")
    return notes


def table1_counts(rows: list[dict], agent: str, versus: str = "pfm") -> dict:
    """Of the cells evaluated for ``agent``: how many meet the paper, are at or above ``versus``, and have a mean
    escape time at or below the paper's."""
    ours = [r for r in rows if r["agent"] == agent and "escape_pct" in r]
    other = {(r["speed_ratio"], r["sensing_ratio"], r["pursuers"]): r for r in rows
             if r["agent"] == versus and "escape_pct" in r}
    at_or_above = [r for r in ours if (r["speed_ratio"], r["sensing_ratio"], r["pursuers"]) in other
                   and r["escape_pct"] >= other[(r["speed_ratio"], r["sensing_ratio"], r["pursuers"])]["escape_pct"]]
    return {"cells": len(ours), "meets_paper": sum(meets_paper(r) for r in ours),
            f"at_or_above_{versus}": len(at_or_above),
            "time_at_or_below_paper": sum(r["escape_time"] is not None
                                          and r["escape_time"] <= r["paper_sr2l_escape_time"] for r in ours)}


TABLE1_FIELDS = ["agent", "seed", "speed_ratio", "sensing_ratio", "pursuers", "escape_pct", "escape_pct_ci95",
                 "paper_sr2l_escape_pct", "escape_time", "paper_sr2l_escape_time", "capture_pct", "timeout_pct",
                 "reward_per_step", "takeover_pct", "episodes"]


def write_table1(rows: list[dict], out_dir: str | Path) -> tuple[Path, Path]:
    """``table1.csv`` (long form) and ``table1.md`` (the paper's layout, ours / paper in each cell)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "table1.csv"
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=TABLE1_FIELDS, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({**row, "escape_pct_ci95": "-".join(map(str, row.get("escape_pct_ci95", [])))})
    ratio_rows, pursuers = table1_grid()
    lines = ["# Table 1: escape % and mean escape time (steps), ours / the paper's SR2L", "",
             "Policies: `sr2l` SR2L deployed (actor + scaffold), `sr2l_actor` its actor alone, `pfm` the planner, "
             "`iac` plain SAC. One training seed: escape % (95% CI). Several: the mean over seeds [lowest-highest "
             "seed].", ""]
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    lines += ["## Counts (of the cells evaluated)", "", *markdown_table(
        ["policy", "seed", "cells", "meet the paper", "at or above PFM", "escape time at or below the paper"],
        count_rows(rows)), ""]
    for agent in agents:
        mine = [r for r in rows if r["agent"] == agent]
        seeds = list(dict.fromkeys(r.get("seed") for r in mine))
        body = []
        for v, r in ratio_rows:
            cells = []
            for m in pursuers:
                found = [x for x in mine if (x["speed_ratio"], x["sensing_ratio"], x["pursuers"]) == (v, r, m)]
                cells += [f"{_escape_text(found)} / {found[0]['paper_sr2l_escape_pct']:g}",
                          f"{_time_text(found)} / {found[0]['paper_sr2l_escape_time']:g}"]
            body.append([f"{v:g}, {r:g}", *cells])
        header = ["V', R'"] + [f"{m}: {what}" for m in pursuers for what in ("%", "time")]
        title = agent.upper() + (f" (training seeds {', '.join(map(str, seeds))})" if seeds != [None] else "")
        lines += [f"## {title}", "", *markdown_table(header, body), ""]
    versus = "pfm" if "pfm" in agents else ""
    for agent in (a for a in agents if a != "pfm"):
        lines += [f"## Where {agent} falls short (of the paper at its precision, or of PFM)", ""]
        for seed in dict.fromkeys(r.get("seed") for r in rows if r["agent"] == agent):
            of_seed = _of_seed(rows, agent, seed)
            counts = table1_counts(of_seed, agent, versus) if versus else table1_counts(of_seed, agent, "none")
            lines += [(f"Seed {seed}: " if seed is not None else "")
                      + f"{counts['cells']} cells: {counts['meets_paper']} meet the paper's escape rate, "
                      + (f"{counts['at_or_above_pfm']} are at or above PFM, " if versus else "")
                      + f"{counts['time_at_or_below_paper']} have a mean escape time at or below the paper's.", ""]
            lines += [f"- {n}" for n in shortfalls(of_seed, agent, versus)] or ["- nowhere"]
            lines.append("")
    md_path = out_dir / "table1.md"
    md_path.write_text("\n".join(lines))
    return csv_path, md_path


def _of_seed(rows: list[dict], agent: str, seed: int | None) -> list[dict]:
    """``agent``'s rows of one training seed, beside every other policy's rows."""
    return [r for r in rows if r["agent"] != agent or r.get("seed") == seed]


def count_rows(rows: list[dict]) -> list[list]:
    """Per policy and training seed: cells, meeting the paper, at or above PFM, escape time at or below the paper."""
    out = []
    for agent in dict.fromkeys(r["agent"] for r in rows if r["agent"] != "pfm"):
        for seed in dict.fromkeys(r.get("seed") for r in rows if r["agent"] == agent):
            c = table1_counts(_of_seed(rows, agent, seed), agent)
            out.append([agent, seed, c["cells"], c["meets_paper"], c["at_or_above_pfm"], c["time_at_or_below_paper"]])
    return out


def _escape_text(found: list[dict]) -> str:
    """One seed: escape % (95% CI); several: mean [lowest-highest]; '-' when not evaluated."""
    found = [x for x in found if "escape_pct" in x]
    if not found:
        return "-"
    if len(found) == 1:
        lo, hi = found[0]["escape_pct_ci95"]
        return f"{found[0]['escape_pct']:g} ({lo:g}-{hi:g})"
    values = [x["escape_pct"] for x in found]
    return f"{sum(values) / len(values):.1f} [{min(values):g}-{max(values):g}]"


def _time_text(found: list[dict]) -> str:
    times = [x["escape_time"] for x in found if x.get("escape_time") is not None]
    if not times:
        return "-"
    return f"{times[0]:g}" if len(times) == 1 else f"{sum(times) / len(times):.1f}"


def default_cell_table(rows: list[dict], cell: Cell) -> list[str]:
    """The default environment's cell for every policy and seed, beside the paper's SR2L, and the paper's reward
    claim (SR2L's reward per step at or above the planner's) checked per seed."""
    v, r, m = cell
    here = [x for x in rows if (x["speed_ratio"], x["sensing_ratio"], x["pursuers"]) == (v, r, m) and "escape_pct" in x]
    if not here:
        return [f"# The default environment ({_cell_name(cell)}): not evaluated"]
    paper = here[0]
    body = [["paper SR2L", None, paper["paper_sr2l_escape_pct"], None, None, None, paper["paper_sr2l_escape_time"],
             None, None]]
    for x in here:
        lo, hi = x["escape_pct_ci95"]
        body.append([x["agent"], x.get("seed"), x["escape_pct"], f"{lo:g}-{hi:g}",
                     x["capture_pct"], x["timeout_pct"], x["escape_time"], x["reward_per_step"], x.get("takeover_pct")])
    header = ["policy", "seed", "escape %", "95% CI", "capture %", "time-out %", "escape time (steps)",
              "reward per step", "planner take-over %"]
    lines = [f"# The default environment ({_cell_name(cell)}), {here[0]['episodes']} paired episodes", "",
             *markdown_table(header, body), ""]
    pfm = next((x for x in here if x["agent"] == "pfm"), None)
    if pfm is not None:
        for x in (x for x in here if x["agent"] == "sr2l"):
            verdict = "holds" if x["reward_per_step"] >= pfm["reward_per_step"] else "does not hold"
            lines.append(f"- seed {x.get('seed')}: SR2L deployed {x['reward_per_step']:g} vs PFM "
                         f"{pfm['reward_per_step']:g} reward per step: the paper's claim {verdict}")
    return lines


def generalisation_table(results: dict[str, list[dict]]) -> list[str]:
    """One line per arena kind found in the results, escape % / capture % / time for each agent."""
    agents = list(results)
    by_arena: dict[str, dict[str, dict]] = {}
    for agent, found in results.items():
        for result in found:
            by_arena.setdefault(result["cell"]["arena"]["kind"], {})[agent] = result["metrics"]
    episodes = sorted({m["episodes"] for arenas in by_arena.values() for m in arenas.values()})
    body = []
    for arena, metrics in by_arena.items():
        cells = []
        for agent in agents:
            row = metrics_row(metrics[agent]) if agent in metrics else {}
            cells += [row.get("escape_pct"), row.get("capture_pct"), row.get("escape_time")]
        body.append([arena, *cells])
    header = ["arena"] + [f"{a}: {what}" for a in agents for what in ("escape %", "capture %", "time")]
    return [f"# Generalisation: the rect200-trained policy in other arenas ({'/'.join(map(str, episodes))} "
            "episodes each)", "", *markdown_table(header, body)]


def convergence_episode(values, window: int = 50, tolerance: float = 0.1) -> int | None:
    """The plateau rule: the first episode whose trailing ``window``-episode mean comes within ``tolerance``
    (relative) of the plateau, the mean of the last 20% of episodes; None when the run is shorter than two windows.

    Works for rewards (negative, higher is better) and rates alike: "within" means ``|mean - plateau| <=
    tolerance * |plateau|`` or better than the plateau.
    """
    values = list(values)
    if len(values) < 2 * window:
        return None
    tail = max(1, len(values) // 5)
    plateau = sum(values[-tail:]) / tail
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


def ablation_rows(runs: dict[str, list[dict]]) -> list[dict]:
    """One row per ablation: the mean over its seeds' ``metrics.json`` of the final evaluation and training time."""
    rows = []
    for name, found in runs.items():
        if not found:
            continue
        metrics = [metrics_row(r["metrics"]) for r in found]
        times = [m["escape_time"] for m in metrics if m["escape_time"] is not None]
        rows.append({"ablation": name, "seeds": len(found), "policy": found[0]["policy"],
                     "escape_pct": _mean(m["escape_pct"] for m in metrics),
                     "capture_pct": _mean(m["capture_pct"] for m in metrics),
                     "escape_time": round(sum(times) / len(times), 1) if times else None,
                     "train_wall_s": round(sum(r["train"]["wall_s"] for r in found) / len(found), 1)})
    return rows


def _mean(values) -> float:
    values = list(values)
    return round(sum(values) / len(values), 1)


def ablation_table(rows: list[dict], title: str) -> list[str]:
    header = ["ablation", "seeds", "policy", "escape %", "capture %", "escape time (steps)", "training wall (s)"]
    body = [[r["ablation"], r["seeds"], r["policy"], r["escape_pct"], r["capture_pct"], r["escape_time"],
             r["train_wall_s"]] for r in rows]
    return [f"# {title}", "", *markdown_table(header, body)]
