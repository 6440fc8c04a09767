"""The convergence study (paper Fig. 5) made of training runs: the episodes each needs to converge (the plateau of
its training reward per step), the actor-alone escape rate along training, and the band figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from cep.analysis.plots import band_plot
from cep.analysis.report import convergence_episode, first_episode_reaching
from cep.runs.records import read_rows


def runs_in(out: Path, agents: list[str]) -> dict[str, list[Path]]:
    """The run folders ``<out>/<agent>/seed<k>`` that hold an ``episodes.csv``, per agent."""
    return {agent: sorted(p.parent for p in (out / agent).glob("seed*/episodes.csv")) for agent in agents}


def plateau_ratio(sr2l: list[int | None], iac: list[int | None]) -> dict:
    """The paper's convergence claim as a number: IAC's episodes to its plateau over SR2L's, seed by seed (the runs
    of the same training seed; None where either has none) and of the means over seeds, with the seeds' range."""
    pairs = [i / s if i and s else None for s, i in zip(sr2l, iac)]
    found = [x for x in pairs if x is not None]
    sr2l_found, iac_found = [x for x in sr2l if x], [x for x in iac if x]
    return {"per_seed": [None if x is None else round(x, 2) for x in pairs],
            "of_means": round(float(np.mean(iac_found)) / float(np.mean(sr2l_found)), 2)
            if sr2l_found and iac_found else None,
            "lowest": round(min(found), 2) if found else None, "highest": round(max(found), 2) if found else None,
            "iac_without_plateau": sum(x is None for x in iac)}


def convergence_summary(out: Path, runs: dict[str, list[Path]], window: int = 50, level: float | None = None) -> dict:
    """Per agent (``runs``: its run folders): the runs, their lengths, the plateau episode of the training reward,
    the final actor-alone escape rate; with SR2L and IAC, the first evaluation reaching ``level`` (default: 95% of
    SR2L's final level). Writes ``convergence.json`` and the figures into ``out``."""
    curves, evals, summary = {}, {}, {}
    agents = list(runs)
    for agent in agents:
        runs_of = [Path(r) / "episodes.csv" for r in runs[agent]]
        curves[agent] = [np.array([r["reward_per_step"] for r in read_rows(p)]) for p in runs_of]
        evals[agent] = [read_rows(p.parent / "evals.csv") if (p.parent / "evals.csv").exists() else [] for p in runs_of]
        summary[agent] = {
            "runs": [p.parent.name for p in runs_of],
            "episodes": [len(c) for c in curves[agent]],
            "converged_at_episode": [convergence_episode(c, window) for c in curves[agent]],
            "final_train_reward_per_step": [float(np.mean(c[-max(1, len(c) // 5):])) for c in curves[agent]],
            "final_actor_escape_rate": [e[-1]["escape_rate"] if e else None for e in evals[agent]],
            "wall_s": [json.loads((p.parent / "metrics.json").read_text())["train"]["wall_s"]
                       if (p.parent / "metrics.json").exists() else None for p in runs_of],
        }
    if "sr2l" in summary and "iac" in summary:
        if level is None:  # SR2L's level: its actor-alone escape rate (mean over seeds) at the end of its budget
            level = 0.95 * float(np.mean([e[-1]["escape_rate"] for e in evals["sr2l"] if e]))
        first = {a: [first_episode_reaching(e, level) for e in evals[a]] for a in ("sr2l", "iac")}
        summary["comparison"] = {"level_escape_rate": level, "first_episode_reaching_level": first,
                                 "plateau_ratio": plateau_ratio(summary["sr2l"]["converged_at_episode"],
                                                                summary["iac"]["converged_at_episode"])}
    markers = {a: float(np.nanmean([x for x in summary[a]["converged_at_episode"] if x] or [np.nan]))
               for a in agents}
    band_plot({a.upper(): curves[a] for a in agents}, out / "fig5_convergence.png", "reward per step (training)",
              "Convergence (mean and min-max over seeds)", window=window,
              markers={a.upper(): m for a, m in markers.items() if np.isfinite(m)})
    eval_curves = {}
    for a in agents:
        if evals[a] and all(evals[a]):
            n = min(len(e) for e in evals[a])
            eval_curves[a.upper()] = [np.array([row["escape_rate"] for row in e[:n]]) for e in evals[a]]
    if eval_curves:
        every = int(next(iter(e for a in agents for e in evals[a] if e))[0]["episode"])
        band_plot(eval_curves, out / "fig5_actor_escape_rate.png", "actor-alone escape rate",
                  f"Escape rate of the actor alone, evaluated every {every} training episodes", window=1,
                  x_every=every)
    (out / "convergence.json").write_text(json.dumps(summary, indent=2))
    return summary
