"""The paper's convergence study (Fig. 5), one command: SR2L and IAC on the default environment over
several seeds, then the reward-per-episode band figure and the episodes each needs to converge.

    python scripts/convergence.py                      # 3 seeds; SR2L 200 episodes, IAC 1500
    python scripts/convergence.py --seeds 0 1 --iac-episodes 600 --out outputs/convergence
    python scripts/convergence.py --out outputs/convergence_gamma099 agent.sac.gamma=0.99   # SB3's discount

Runs go through Hydra multiruns of ``cep.train`` with ``experiment=convergence`` (the actor alone is
evaluated every 25 episodes on 100 seeds) into ``<out>/<agent>/seed<k>``; re-running skips finished
runs and resumes interrupted ones. Writes ``<out>/convergence.json`` and ``fig5_convergence.png``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from cep.plots import band_plot
from cep.report import convergence_episode, first_episode_reaching
from cep.records import read_rows

ROOT = Path(__file__).resolve().parents[1]


def run_sweep(agent: str, seeds: list[int], episodes: int, out: Path, jobs: int, overrides: list[str]) -> None:
    cmd = [sys.executable, "-m", "cep.train", "-m", "hydra/launcher=joblib", f"hydra.launcher.n_jobs={jobs}",
           "experiment=convergence", f"agent={agent}", "seed=" + ",".join(map(str, seeds)),
           f"train.episodes={episodes}", "train.progress_bar=false",
           f"hydra.sweep.dir={out / agent}", "hydra.sweep.subdir=seed${seed}", *overrides]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)


def analyse(out: Path, agents: list[str], window: int) -> dict:
    curves, evals, summary = {}, {}, {}
    for agent in agents:
        runs = sorted((out / agent).glob("seed*/episodes.csv"))
        curves[agent] = [np.array([r["reward_per_step"] for r in read_rows(p)]) for p in runs]
        evals[agent] = [read_rows(p.parent / "evals.csv") if (p.parent / "evals.csv").exists() else [] for p in runs]
        summary[agent] = {
            "seeds": [p.parent.name for p in runs],
            "episodes": [len(c) for c in curves[agent]],
            "converged_at_episode": [convergence_episode(c, window) for c in curves[agent]],
            "final_train_reward_per_step": [float(np.mean(c[-max(1, len(c) // 5):])) for c in curves[agent]],
            "final_actor_escape_rate": [e[-1]["escape_rate"] if e else None for e in evals[agent]],
            "wall_s": [json.loads((p.parent / "metrics.json").read_text())["train"]["wall_s"]
                       if (p.parent / "metrics.json").exists() else None for p in runs],
        }
    if "sr2l" in summary and "iac" in summary:
        # SR2L's level: its actor-alone escape rate (mean over seeds) at the end of its budget
        level = float(np.mean([e[-1]["escape_rate"] for e in evals["sr2l"] if e]))
        summary["comparison"] = {
            "sr2l_level_escape_rate": level,
            "iac_first_episode_reaching_95pct_of_level": [first_episode_reaching(e, 0.95 * level)
                                                           for e in evals["iac"]],
            "sr2l_first_episode_reaching_95pct_of_level": [first_episode_reaching(e, 0.95 * level)
                                                            for e in evals["sr2l"]],
        }
    markers = {a: float(np.nanmean([x for x in summary[a]["converged_at_episode"] if x] or [np.nan]))
               for a in agents}
    band_plot({a.upper(): curves[a] for a in agents}, out / "fig5_convergence.png", "reward per step (training)",
              "Convergence: SR2L vs IAC (mean and min-max over seeds)", window=window,
              markers={a.upper(): m for a, m in markers.items() if np.isfinite(m)})
    eval_curves = {}
    for a in agents:
        if evals[a] and all(evals[a]):
            n = min(len(e) for e in evals[a])
            eval_curves[a.upper()] = [np.array([row["escape_rate"] for row in e[:n]]) for e in evals[a]]
    if eval_curves:
        every = int(evals[agents[0]][0][0]["episode"])
        band_plot(eval_curves, out / "fig5_actor_escape_rate.png", "actor-alone escape rate (100 episodes)",
                  f"Escape rate of the actor alone, evaluated every {every} training episodes", window=1,
                  x_every=every)
    (out / "convergence.json").write_text(json.dumps(summary, indent=2))
    return summary


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--sr2l-episodes", type=int, default=200)
    parser.add_argument("--iac-episodes", type=int, default=1500)
    parser.add_argument("--out", type=Path, default=ROOT / "outputs" / "convergence")
    parser.add_argument("--jobs", type=int, default=2, help="parallel training runs")
    parser.add_argument("--window", type=int, default=50, help="episodes of the trailing mean")
    parser.add_argument("--analyse-only", action="store_true")
    parser.add_argument("overrides", nargs="*", help="more cep.train overrides for both, e.g. agent.sac.gamma=0.99")
    args = parser.parse_args(argv)
    if not args.analyse_only:
        run_sweep("sr2l", args.seeds, args.sr2l_episodes, args.out, args.jobs, args.overrides)
        run_sweep("iac", args.seeds, args.iac_episodes, args.out, args.jobs, args.overrides)
    print(json.dumps(analyse(args.out, ["sr2l", "iac"], args.window), indent=2))


if __name__ == "__main__":
    main()
