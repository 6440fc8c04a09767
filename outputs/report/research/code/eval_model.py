"""Evaluate a saved model (actor alone, deployed SR2L) or the planner on Table 1 cells.

    python research/eval_model.py OUT.json --model runs/X/model.zip [--frames 1] [--beta 10] \
        [--policies actor,deployed] [--cells all|screen] [--episodes 500]
    python research/eval_model.py OUT.json --policies pfm --cells all --episodes 500
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import torch  # noqa: E402

from research import lh as L  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--model")
    ap.add_argument("--frames", type=int, default=1)
    ap.add_argument("--beta", type=float, default=10.0)
    ap.add_argument("--policies", default="actor,deployed")
    ap.add_argument("--cells", default="all", choices=["all", "screen"])
    ap.add_argument("--episodes", type=int, default=500)
    args = ap.parse_args()
    torch.set_num_threads(1)
    model = None
    if args.model:
        from stable_baselines3 import SAC

        model = SAC.load(args.model, device="cpu")
    cells = L.ALL_CELLS if args.cells == "all" else L.SCREEN_CELLS
    out = Path(args.out)
    result = json.loads(out.read_text()) if out.exists() else {"model": args.model, "episodes": args.episodes,
                                                                 "policies": {}}
    for pol in args.policies.split(","):
        if pol == "pfm":
            policy = L.PlannerPolicy()
        elif pol == "actor":
            policy = L.ActorPolicy(model)
        else:
            policy = L.DeployedSR2L(model, args.beta)
        done = result["policies"].setdefault(pol, {})
        for cell in cells:
            name = L.cell_name(cell)
            if name in done:
                continue
            m = L.evaluate_cell(policy, cell, args.episodes, args.frames)
            done[name] = m
            out.write_text(json.dumps(result))
            print(pol, name, f"escape {m['escape_rate']:.3f} capture {m['capture_rate']:.3f} "
                  f"timeout {m['timeout_rate']:.3f} t_esc {m['mean_escape_steps']} "
                  f"takeover {m.get('takeover_rate', '')} ({m['wall_s']} s)", flush=True)


if __name__ == "__main__":
    main()
