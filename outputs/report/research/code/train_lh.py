"""Train one long-horizon configuration and evaluate it.

    python research/train_lh.py NAME key=value ... [--eval screen|all|none] [--episodes 300] [--policies actor,deployed]

Writes runs/NAME/{model.zip, train.json, episodes.csv, evals.csv} and research/results/NAME.json
(the evaluation: per policy, per cell). Keys are LHConfig fields (research/lh.py).
"""

from __future__ import annotations

import argparse
import ast
import csv
import json
import sys
from dataclasses import fields
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from research import lh as L  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def parse_overrides(items):
    types = {f.name: f.type for f in fields(L.LHConfig)}
    out = {}
    for item in items:
        key, value = item.split("=", 1)
        if key not in types:
            raise SystemExit(f"unknown key {key!r}; known: {sorted(types)}")
        if key in ("capture_penalty", "train_env", "agent", "reward", "timeout", "eval_cell"):
            out[key] = value
        else:
            out[key] = ast.literal_eval(value)
    return out


def write_csv(rows, path):
    if not rows:
        return
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("name")
    ap.add_argument("overrides", nargs="*")
    ap.add_argument("--eval", default="screen", choices=["screen", "all", "none"])
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--policies", default="actor,deployed")
    args = ap.parse_args()
    lh = L.LHConfig(**parse_overrides(args.overrides))
    run = ROOT / "runs" / args.name
    run.mkdir(parents=True, exist_ok=True)

    on_eval = None
    if lh.eval_every:
        cell = L.parse_cell(lh.eval_cell)

        def on_eval(model):
            m = L.evaluate_cell(L.ActorPolicy(model), cell, lh.eval_episodes, lh.frames)
            return {k: m[k] for k in ("escape_rate", "capture_rate", "timeout_rate", "mean_escape_steps")}

    model, info, cb = L.train(lh, on_eval)
    model.save(run / "model.zip")
    (run / "train.json").write_text(json.dumps(info, indent=2))
    write_csv(cb.rows, run / "episodes.csv")
    write_csv(cb.evals, run / "evals.csv")
    print(json.dumps(info), flush=True)
    if args.eval == "none":
        return
    cells = L.SCREEN_CELLS if args.eval == "screen" else L.ALL_CELLS
    result = {"run": args.name, "train": info, "episodes": args.episodes, "policies": {}}
    for pol in args.policies.split(","):
        policy = L.ActorPolicy(model) if pol == "actor" else L.DeployedSR2L(model, lh.beta)
        result["policies"][pol] = {}
        for cell in cells:
            m = L.evaluate_cell(policy, cell, args.episodes, lh.frames)
            result["policies"][pol][L.cell_name(cell)] = m
            print(pol, L.cell_name(cell), f"escape {m['escape_rate']:.3f} capture {m['capture_rate']:.3f} "
                  f"timeout {m['timeout_rate']:.3f} t_esc {m['mean_escape_steps']} "
                  f"takeover {m.get('takeover_rate', '')}", flush=True)
    out = ROOT / "research" / "results" / f"{args.name}_{args.eval}{args.episodes}.json"
    out.write_text(json.dumps(result))


if __name__ == "__main__":
    main()
