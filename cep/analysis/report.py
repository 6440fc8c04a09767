"""Tables of our results beside the paper's: Table 1 with each policy against PFM on the same episodes, the headline,
the default cell, generalisation, ablations, convergence measures.

The paper's numbers are :func:`cep.runs.paper.paper_table1`; the Table 1 grid is the paper's table itself. The paired
verdicts are :mod:`cep.analysis.significance`'s. Every table goes through :func:`markdown_table`.
"""

from __future__ import annotations

import csv
import functools
import json
import math
from pathlib import Path
from typing import Iterable, Sequence

from cep.analysis.significance import paired, seed_interval
from cep.runs.episodes import read_episodes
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
                row.update(metrics_row(result["metrics"]), dir=result.get("dir"))
            rows.append(row)
    return rows


def cell_key(row: dict) -> Cell:
    return row["speed_ratio"], row["sensing_ratio"], row["pursuers"]


@functools.lru_cache(maxsize=256)
def _escapes(path: str, *version: int) -> tuple[tuple[bool, ...], tuple[int, ...]]:
    """Each episode's outcome and seed of an ``episodes.csv`` (``version``: its mtime and size, so a rewritten file
    is read again), read once however many pairings use it."""
    episodes = read_episodes(path)
    return tuple(e.escaped for e in episodes), tuple(e.seed for e in episodes)


def _escapes_of(folder: str):
    stat = (Path(folder) / "episodes.csv").stat()
    return _escapes(str(Path(folder) / "episodes.csv"), stat.st_mtime_ns, stat.st_size)


def paired_rows(row: dict, other: dict):
    """McNemar's exact test of two evaluated rows (each with the ``dir`` of its ``episodes.csv``) on their episodes."""
    (ours, seeds), (theirs, their_seeds) = _escapes_of(row["dir"]), _escapes_of(other["dir"])
    return paired(ours, theirs, seeds, their_seeds)


def add_paired(rows: list[dict], baseline: str = "pfm") -> list[dict]:
    """Each evaluated row of another policy gets, against ``baseline``'s row of its cell (both with the ``dir``
    holding their ``episodes.csv``), the discordant episodes ``only_ours`` and ``only_<baseline>``, McNemar's exact
    ``p_vs_<baseline>`` and the verdict ``vs_<baseline>`` (above, tied, below). Returns ``rows``, changed in place."""
    base = {cell_key(r): r for r in rows if r["agent"] == baseline and r.get("dir")}
    for row in rows:
        other = base.get(cell_key(row))
        if row["agent"] == baseline or not row.get("dir") or other is None:
            continue
        result = paired_rows(row, other)
        row.update({"only_ours": result.only_policy, f"only_{baseline}": result.only_baseline,
                    f"p_vs_{baseline}": round(result.p, 6), f"vs_{baseline}": result.verdict})
    return rows


def paired_by_seed(rows: list[dict], agent: str, baseline: str) -> list[dict]:
    """``agent`` against ``baseline`` of the same training seed, cell by cell on the same episodes (both rows with the
    ``dir`` of their ``episodes.csv``): per (seed, cell) the episodes only ``agent`` escaped, those only ``baseline``
    escaped, McNemar's exact p and the verdict (above, tied, below)."""
    base = {(r.get("seed"), cell_key(r)): r for r in rows if r["agent"] == baseline and r.get("dir")}
    out = []
    for row in rows:
        other = base.get((row.get("seed"), cell_key(row)))
        if row["agent"] != agent or not row.get("dir") or other is None:
            continue
        result = paired_rows(row, other)
        out.append({"agent": agent, "versus": baseline, "seed": row.get("seed"), "speed_ratio": row["speed_ratio"],
                    "sensing_ratio": row["sensing_ratio"], "pursuers": row["pursuers"], "escape_pct": row["escape_pct"],
                    "versus_escape_pct": other["escape_pct"], "only_agent": result.only_policy,
                    "only_versus": result.only_baseline, "p": round(result.p, 6), "verdict": result.verdict})
    return out


def verdict_counts(pairs: list[dict]) -> dict:
    """Per training seed (in order) the cells strictly above, tied with and strictly below (:func:`paired_by_seed`)."""
    seeds = list(dict.fromkeys(p["seed"] for p in pairs))
    return {key: [sum(p["verdict"] == key for p in pairs if p["seed"] == s) for s in seeds]
            for key in ("above", "tied", "below")} | {"seeds": seeds}


def read_table1(path: str | Path) -> list[dict]:
    """The rows of a ``table1.csv`` (:func:`write_table1`) back as :func:`table1_rows` makes them, without ``dir``:
    numbers as numbers, empty fields as None, the interval as a pair."""
    def number(text: str):
        if text == "":
            return None
        value = float(text)
        return int(value) if value.is_integer() and "." not in text else value

    rows = []
    with open(path, newline="") as f:
        for raw in csv.DictReader(f):
            row = {}
            for key, text in raw.items():
                if key in ("agent", "vs_pfm"):
                    row[key] = text or None
                elif key == "escape_pct_ci95":
                    row[key] = [float(x) for x in text.split("-")] if text else []
                else:
                    row[key] = number(text)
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
    """Each cell where ``agent`` falls short of the paper (:func:`meets_paper`), or is strictly below ``versus`` on the
    same episodes (:func:`add_paired`)."""
    ours = {cell_key(r): r for r in rows if r["agent"] == agent}
    other = {cell_key(r): r for r in rows if r["agent"] == versus}
    notes = []
    for key, row in ours.items():
        if "escape_pct" not in row:
            notes.append(f"{_cell_name(key)}: not evaluated")
            continue
        lo, hi = row["escape_pct_ci95"]
        if not meets_paper(row):
            notes.append(f"{_cell_name(key)}: {agent} {row['escape_pct']}% (95% CI {lo}-{hi}) "
                         f"< paper {row['paper_sr2l_escape_pct']:g}%")
        if row.get(f"vs_{versus}") == "below":
            notes.append(f"{_cell_name(key)}: {agent} {row['escape_pct']}% < {versus} {other[key]['escape_pct']}% "
                         f"(escaped only by {agent} {row['only_ours']}, only by {versus} {row[f'only_{versus}']} "
                         f"episodes; p = {row[f'p_vs_{versus}']:.2g})")
    return notes


def table1_counts(rows: list[dict], agent: str, versus: str = "pfm") -> dict:
    """Of the cells evaluated for ``agent``: how many meet the paper, are strictly above ``versus`` (p < 0.05 on the
    same episodes, :func:`add_paired`), tied with it, strictly below it, and have a mean escape time at or below the
    paper's."""
    ours = [r for r in rows if r["agent"] == agent and "escape_pct" in r]
    verdicts = [r.get(f"vs_{versus}") for r in ours]
    return {"cells": len(ours), "meets_paper": sum(meets_paper(r) for r in ours),
            "above": verdicts.count("above"), "tied": verdicts.count("tied"), "below": verdicts.count("below"),
            "time_at_or_below_paper": sum(r["escape_time"] is not None
                                          and r["escape_time"] <= r["paper_sr2l_escape_time"] for r in ours)}


TABLE1_FIELDS = ["agent", "seed", "speed_ratio", "sensing_ratio", "pursuers", "escape_pct", "escape_pct_ci95",
                 "paper_sr2l_escape_pct", "escape_time", "paper_sr2l_escape_time", "capture_pct", "timeout_pct",
                 "reward_per_step", "takeover_pct", "episodes", "only_ours", "only_pfm", "p_vs_pfm", "vs_pfm"]


def write_table1(rows: list[dict], out_dir: str | Path, labels: dict[str, str] | None = None) -> tuple[Path, Path]:
    """``table1.csv`` (long form) and ``table1.md`` (the counts per policy and seed, then the paper's layout, ours /
    paper in each cell, then each policy's shortfalls); ``labels``: a policy's name -> its description."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "table1.csv"
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=TABLE1_FIELDS, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({**row, "escape_pct_ci95": "-".join(map(str, row.get("escape_pct_ci95", [])))})
    ratio_rows, pursuers = table1_grid()
    labels = labels or {}
    found = list(dict.fromkeys(r["agent"] for r in rows))
    agents = [a for a in labels if a in found] + [a for a in found if a not in labels]
    lines = ["# Table 1: escape % and mean escape time (steps), ours / the paper's SR2L", "",
             *[f"- `{a}`: {labels[a]}" for a in agents if a in labels], "",
             "One training seed: escape % (95% CI). Several: the mean over seeds [lowest-highest seed]. Against PFM "
             "on the same episodes: strictly above or below where McNemar's exact p < 0.05 on the episodes only one of "
             "the two escaped, tied otherwise.", "",
             "## Counts (of the cells evaluated)", "", *markdown_table(
                 ["policy", "seed", "cells", "meet the paper", "strictly above PFM", "tied with PFM",
                  "strictly below PFM", "escape time at or below the paper"], count_rows(rows)), ""]
    for agent in agents:
        mine = [r for r in rows if r["agent"] == agent]
        seeds = list(dict.fromkeys(r.get("seed") for r in mine))
        body = []
        for v, r in ratio_rows:
            cells = []
            for m in pursuers:
                found = [x for x in mine if cell_key(x) == (v, r, m)]
                cells += [f"{_escape_text(found)} / {found[0]['paper_sr2l_escape_pct']:g}",
                          f"{_time_text(found)} / {found[0]['paper_sr2l_escape_time']:g}"]
            body.append([f"{v:g}, {r:g}", *cells])
        header = ["V', R'"] + [f"{m}: {what}" for m in pursuers for what in ("%", "time")]
        title = f"`{agent}`" + (f" (training seeds {', '.join(map(str, seeds))})" if seeds != [None] else "")
        lines += [f"## {title}", "", *markdown_table(header, body), ""]
    versus = "pfm" if "pfm" in agents else ""
    for agent in (a for a in agents if a != "pfm"):
        lines += [f"## Where `{agent}` falls short (of the paper at its precision, or strictly of PFM)", ""]
        for seed in dict.fromkeys(r.get("seed") for r in rows if r["agent"] == agent):
            of_seed = _of_seed(rows, agent, seed)
            counts = table1_counts(of_seed, agent, versus or "none")
            lines += [(f"Seed {seed}: " if seed is not None else "")
                      + f"{counts['cells']} cells: {counts['meets_paper']} meet the paper's escape rate, "
                      + (f"{counts['above']} strictly above PFM, {counts['tied']} tied, {counts['below']} strictly "
                         "below, " if versus else "")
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
    """Per policy and training seed: cells, meeting the paper, strictly above / tied with / strictly below PFM,
    escape time at or below the paper."""
    out = []
    for agent in dict.fromkeys(r["agent"] for r in rows if r["agent"] != "pfm"):
        for seed in dict.fromkeys(r.get("seed") for r in rows if r["agent"] == agent):
            c = table1_counts(_of_seed(rows, agent, seed), agent)
            out.append([agent, seed, c["cells"], c["meets_paper"], c["above"], c["tied"], c["below"],
                        c["time_at_or_below_paper"]])
    pfm = [r for r in rows if r["agent"] == "pfm" and "escape_pct" in r]
    if pfm:
        out.append(["pfm", None, len(pfm), sum(meets_paper(r) for r in pfm), None, None, None,
                    sum(r["escape_time"] is not None and r["escape_time"] <= r["paper_sr2l_escape_time"]
                        for r in pfm)])
    return out


def headline(rows: list[dict], default_cell: Cell, labels: dict[str, str]) -> list[dict]:
    """One row per policy of ``labels`` (in that order): its training seeds; the mean escape over Table 1 of each seed
    and over all, with rliable's 95% stratified bootstrap interval (runs resampled within each cell); per seed the
    cells strictly above, tied with and strictly below PFM and those meeting the paper; in the default cell the mean
    escape time and reward per step (means over seeds)."""
    out = []
    for agent, label in labels.items():
        mine = [r for r in rows if r["agent"] == agent and "escape_pct" in r]
        if not mine:
            continue
        seeds = list(dict.fromkeys(r.get("seed") for r in mine))
        by_seed = [sorted((r for r in mine if r.get("seed") == s), key=cell_key) for s in seeds]
        mean, low, high = seed_interval([[r["escape_pct"] for r in of_seed] for of_seed in by_seed])
        counts = [table1_counts(_of_seed(rows, agent, s), agent) for s in seeds] if agent != "pfm" else [{
            "above": None, "tied": None, "below": None, "meets_paper": sum(meets_paper(r) for r in mine)}]
        default = [r for r in mine if cell_key(r) == default_cell]
        times = [r["escape_time"] for r in default if r["escape_time"] is not None]
        out.append({"policy": agent, "label": label, "seeds": seeds if seeds != [None] else [],
                    "mean_escape_pct": round(mean, 2), "mean_escape_pct_ci95": [round(low, 2), round(high, 2)],
                    "seed_mean_escape_pct": [round(sum(r["escape_pct"] for r in of_seed) / len(of_seed), 2)
                                             for of_seed in by_seed],
                    **{key: [c[key] for c in counts] for key in ("above", "tied", "below", "meets_paper")},
                    "default_escape_time": round(sum(times) / len(times), 1) if times else None,
                    "default_reward_per_step": round(sum(r["reward_per_step"] for r in default) / len(default), 4)
                    if default else None})
    return out


def headline_table(rows: list[dict]) -> list[str]:
    """The headline as markdown, one row per policy (:func:`headline`); the README shows it."""
    def per_seed(values):
        return " / ".join(map(str, values)) if values[0] is not None else "-"

    body = []
    against = any("versus_sr2l" in r for r in rows)
    for r in rows:
        low, high = r["mean_escape_pct_ci95"]
        interval = f" ({low:.1f}-{high:.1f})" if len(r["seeds"]) > 1 else ""
        seed_means = " / ".join(f"{x:.1f}" for x in r["seed_mean_escape_pct"]) if r["seeds"] else "-"
        versus = r.get("versus_sr2l")
        body.append([r["label"], len(r["seeds"]) or "-", f"{r['mean_escape_pct']:.1f}{interval}", seed_means,
                     per_seed(r["above"]), per_seed(r["below"]),
                     *([f"{per_seed(versus['above'])} ; {per_seed(versus['below'])}" if versus else "-"]
                       if against else []),
                     r["default_escape_time"], f"{r['default_reward_per_step']:.4f}"])
    return markdown_table(["policy", "training seeds",
                           "mean escape over Table 1, % (95% stratified bootstrap CI over runs and cells)",
                           "mean escape per seed, %", "cells strictly above PFM, per seed",
                           "cells strictly below PFM, per seed",
                           *(["cells strictly above ; below SR2L deployed of its seed"] if against else []),
                           "default cell: escape time (steps)", "default cell: reward per step"], body)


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
