"""The paper's convergence study (Fig. 5), one command: SR2L and IAC on the default environment over
several seeds, then the reward-per-episode band figure and the episodes each needs to converge.

    python scripts/convergence.py                      # 3 seeds; SR2L 200 episodes, IAC 1500
    python scripts/convergence.py --seeds 0 1 --iac-episodes 600 --out outputs/convergence
    python scripts/convergence.py --out outputs/convergence_gamma099 agent.sac.gamma=0.99   # SB3's discount
    python scripts/convergence.py --level 0.9          # episodes until each actor alone escapes 90%
    python scripts/convergence.py --out outputs/convergence_long_horizon --level 0.9 \
        --sr2l-overrides agent.scaffold.store_action=executed agent.scaffold.reward=env -- \
        agent.sac.gamma=0.95 train.capture_penalty=horizon train.cells=table1   # the long-horizon formulation

Runs go through Hydra multiruns of ``cep.train`` with the actor alone evaluated every 5 episodes on 100 seeds
(:data:`cep.runs.paper.DURING_TRAINING`) into ``<out>/<agent>/seed<k>``; re-running skips finished
runs and resumes interrupted ones. Writes ``<out>/convergence.json`` and ``fig5_*.png``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from cep.analysis.convergence import convergence_summary, runs_in
from cep.runs.paper import DURING_TRAINING

ROOT = Path(__file__).resolve().parents[1]


def run_sweep(agent: str, seeds: list[int], episodes: int, out: Path, jobs: int, overrides: list[str]) -> None:
    cmd = [sys.executable, "-m", "cep.train", "-m", "hydra/launcher=joblib", f"hydra.launcher.n_jobs={jobs}",
           *DURING_TRAINING, f"agent={agent}", "seed=" + ",".join(map(str, seeds)),
           f"train.episodes={episodes}", "train.progress_bar=false",
           f"hydra.sweep.dir={out / agent}", "hydra.sweep.subdir=seed${seed}", *overrides]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--sr2l-episodes", type=int, default=200)
    parser.add_argument("--iac-episodes", type=int, default=1500)
    parser.add_argument("--out", type=Path, default=ROOT / "outputs" / "convergence")
    parser.add_argument("--jobs", type=int, default=2, help="parallel training runs")
    parser.add_argument("--window", type=int, default=50, help="episodes of the trailing mean")
    parser.add_argument("--level", type=float, help="actor-alone escape rate to reach (default: 95%% of SR2L's)")
    parser.add_argument("--analyse-only", action="store_true")
    parser.add_argument("--sr2l-overrides", nargs="*", default=[], help="cep.train overrides for SR2L only "
                        "(its scaffold's keys); end the list with --")
    parser.add_argument("overrides", nargs="*", help="more cep.train overrides for both, e.g. agent.sac.gamma=0.99")
    args = parser.parse_args(argv)
    if not args.analyse_only:
        run_sweep("sr2l", args.seeds, args.sr2l_episodes, args.out, args.jobs, args.overrides + args.sr2l_overrides)
        run_sweep("iac", args.seeds, args.iac_episodes, args.out, args.jobs, args.overrides)
    print(json.dumps(convergence_summary(args.out, runs_in(args.out, ["sr2l", "iac"]), args.window, args.level),
                     indent=2))


if __name__ == "__main__":
    main()
