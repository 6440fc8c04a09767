"""Regenerate the paper's figures from our runs into one folder.

    python scripts/figures.py --sr2l <run> --mc sr2l=<cell dir> pfm=<cell dir> [iac=<cell dir>] \
        --out outputs/report [--seed 1000000]

Fig. 3 (escape sequence at three time steps) and Fig. 4 (LIDAR / boundary / state against the ray
angle, at step 25) from one SR2L episode, with its GIF; Fig. 6 from the 1000-episode evaluations of
the default-environment cell (``episodes.csv`` of ``cep.evaluate``). Fig. 5 is scripts/convergence.py.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from stable_baselines3 import SAC

from cep.config import load_run_config
from cep.figures import escape_gif, escape_sequence, monte_carlo_figure, record_episode, sensor_figure
from cep.records import read_rows


def episode_figures(run: Path, out: Path, seed: int, max_tries: int = 50) -> dict:
    """Fig. 3, Fig. 4 and the GIF from the first escaping episode of the seed bank, from ``seed`` on."""
    typed = load_run_config(run)
    model = SAC.load(run / "model.zip", device="cpu")
    act = lambda obs, inner: model.predict(obs, deterministic=True)[0]  # noqa: E731
    for k in range(max_tries):
        episode = record_episode(typed.env_kwargs(), act, seed + k, snapshot_steps=(25,))
        if episode["info"]["is_success"] and 25 in episode["snapshots"]:
            break
    else:
        raise SystemExit(f"no escape lasting 25+ steps in seeds {seed}..{seed + max_tries - 1}: no Fig. 3 / 4 to draw")
    steps = episode["steps"]
    escape_sequence(episode["frames"], (25, 50, steps), out / "fig3_escape_sequence.png",
                    f"SR2L evader, seed {seed + k}: escaped after {steps} steps")
    sensor_figure(episode["snapshots"][25], out / "fig4_sensors.png")
    escape_gif(episode["frames"], out / "escape.gif")
    return {"seed": seed + k, "steps": steps, "escaped": bool(episode["info"]["is_success"])}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sr2l", type=Path, required=True, help="a trained SR2L run folder")
    parser.add_argument("--mc", nargs="+", default=[], metavar="AGENT=DIR",
                        help="the default-env evaluation folder (holding episodes.csv) of each agent")
    parser.add_argument("--out", type=Path, default=Path("outputs/report"))
    parser.add_argument("--seed", type=int, default=1_000_000)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    report = {"episode": episode_figures(args.sr2l, args.out, args.seed)}
    if args.mc:
        runs = {}
        for item in args.mc:
            agent, _, folder = item.partition("=")
            runs[agent.upper()] = read_rows(Path(folder) / "episodes.csv")
        monte_carlo_figure(runs, args.out / "fig6_monte_carlo.png")
        report["monte_carlo"] = sorted(runs)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
