"""Regenerate the paper's figures from our runs into one folder.

    python scripts/figures.py --sr2l <run> --mc sr2l=<cell dir> pfm=<cell dir> [iac=<cell dir>] \
        --out outputs/figures [--seed 1000000] [--policy deployed|actor]

Fig. 3 (escape sequence at three time steps) and Fig. 4 (LIDAR / boundary / state against the ray
angle, at step 25) from one SR2L episode, with its GIF; Fig. 6 from the 1000-episode evaluations of
the default-environment cell (``episodes.csv`` of ``cep.evaluate``). Fig. 5 is scripts/convergence.py.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cep.agents.policies import SR2L_MODES, load_policy
from cep.analysis.figures import episode_figures, monte_carlo_figure
from cep.runs.run_files import load_run_config
from cep.runs.episodes import read_episodes


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sr2l", type=Path, required=True, help="a trained SR2L run folder")
    parser.add_argument("--policy", choices=SR2L_MODES, default="deployed")
    parser.add_argument("--mc", nargs="+", default=[], metavar="AGENT=DIR",
                        help="the default-env evaluation folder (holding episodes.csv) of each agent")
    parser.add_argument("--out", type=Path, default=Path("outputs/figures"))
    parser.add_argument("--seed", type=int, default=1_000_000)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    env_kwargs = load_run_config(args.sr2l).env_kwargs()
    title = "SR2L evader" + (" (actor alone)" if args.policy == "actor" else "")
    report = {"episode": episode_figures(env_kwargs, load_policy(args.sr2l, args.policy), args.out, args.seed, title)}
    if args.mc:
        runs = {}
        for item in args.mc:
            agent, _, folder = item.partition("=")
            runs[agent.upper()] = read_episodes(Path(folder) / "episodes.csv")
        monte_carlo_figure(runs, args.out / "fig6_monte_carlo.png")
        report["monte_carlo"] = sorted(runs)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
