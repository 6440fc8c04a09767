"""Screen SR2L variants (long-horizon, counterfactual, distilled) on the cells where they differ.

    python scripts/studies/screen.py --variant paper --variant cf4 agent.scaffold.counterfactuals=4 \\
        --variant long_horizon experiment=study/long_horizon --episodes 300 --seeds 0 --eval-episodes 300

Each variant is a label and its ``cep.train`` overrides (one config value per idea). Each run trains
``--episodes`` episodes into ``<out>/<label>_seed<k>``, then ``cep.evaluate`` plays the actor alone and
the deployed policy on each screen cell (``--cells``, V',R',pursuers; the paired seed bank), beside
PFM on the same cells. Runs go ``--jobs`` at a time; finished runs and evaluations are skipped on a
re-run. Writes ``<out>/screen.md`` and ``screen.json``: per variant and policy the escape % of each
cell (mean over seeds, with the seeds' range), their mean, the training wall time, env steps/s
and the counterfactuals' cost per step.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from cep.analysis.report import cell_of, collect_results, markdown_table, metrics_row
from cep.runs.scheduler import Step, run_steps

ROOT = Path(__file__).resolve().parents[2]
SCREEN_CELLS = ["1,1,50", "1,1,20", "1.5,1.5,30", "2,2,50"]


def call(cmd: list[str], log: Path) -> None:
    print("+", " ".join(cmd), flush=True)
    with open(log, "a") as f:
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=f, stderr=subprocess.STDOUT)


def evaluate_cells(policies: list[str] | None, model: list[str], cells: list[str], episodes: int, out: Path) -> None:
    """Each cell with each SR2L policy (or, ``policies`` None, the agent of ``model`` itself) into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    prefix = "${eval.policy}_" if policies else ""
    for cell in cells:
        v, r, m = cell.split(",")
        names = [f"{p}_" for p in policies] if policies else [""]
        if all((out / f"{n}V{float(v)}_R{float(r)}_m{m}" / "evaluation.json").is_file() for n in names):
            continue
        call([sys.executable, "-m", "cep.evaluate", "-m", *model,
              *(["eval.policy=" + ",".join(policies)] if policies else []),
              f"speed_ratio={v}", f"sensing_ratio={r}", f"pursuers={m}", f"eval.episodes={episodes}",
              f"hydra.sweep.dir={out}",
              f"hydra.sweep.subdir={prefix}V${{speed_ratio}}_R${{sensing_ratio}}_m${{pursuers}}"],
             out / "evaluate.log")


def train_and_screen(label: str, overrides: list[str], seed: int, args) -> None:
    run = args.out / f"{label}_seed{seed}"
    run.mkdir(parents=True, exist_ok=True)
    if not (run / "metrics.json").is_file():
        call([sys.executable, "-m", "cep.train", "agent=sr2l", *overrides, f"seed={seed}",
              f"train.episodes={args.episodes}", "train.progress_bar=false", "eval.policy=actor",
              f"eval.episodes={args.eval_episodes}", f"hydra.run.dir={run}"], run / "screen.log")
    evaluate_cells(["actor", "deployed"], ["agent=sr2l", f"model={run}"], args.cells, args.eval_episodes,
                   run / "screen")


def summarise(args, variants: dict[str, list[str]]) -> list[dict]:
    pfm = {cell_of(r): metrics_row(r["metrics"]) for r in collect_results(args.out / "pfm")}
    rows = [{"variant": "PFM", "policy": "-", "overrides": "agent=planner", "seeds": 1,
             "cells": {c: pfm[key]["escape_pct"] for c, key in cell_keys(args.cells) if key in pfm},
             "reward_per_step": {c: pfm[key]["reward_per_step"] for c, key in cell_keys(args.cells) if key in pfm}}]
    for label, overrides in variants.items():
        runs = [args.out / f"{label}_seed{s}" for s in args.seeds
                if (args.out / f"{label}_seed{s}" / "metrics.json").is_file()]
        trains = [json.loads((run / "metrics.json").read_text())["train"] for run in runs]
        results = [r for run in runs for r in collect_results(run / "screen")]
        for policy, recorded in (("actor", "sr2l_actor"), ("deployed", "sr2l")):  # as evaluation.json names them
            cells, rewards = {}, {}
            for c, key in cell_keys(args.cells):
                found = [metrics_row(r["metrics"]) for r in results if r["policy"] == recorded and cell_of(r) == key]
                if found:
                    escapes = [f["escape_pct"] for f in found]
                    cells[c] = round(sum(escapes) / len(escapes), 1)
                    cells[c + " range"] = [min(escapes), max(escapes)]
                    rewards[c] = round(sum(f["reward_per_step"] for f in found) / len(found), 4)
            rows.append({"variant": label, "policy": policy, "overrides": " ".join(overrides), "seeds": len(runs),
                         "cells": cells, "reward_per_step": rewards,
                         "train_wall_s": mean([t["wall_s"] for t in trains]),
                         "env_steps": mean([t["num_timesteps"] for t in trains]),
                         "steps_per_s": mean([t["steps_per_s"] for t in trains]),
                         "counterfactual_us_per_step": mean([t.get("counterfactual_us_per_step") for t in trains])})
    return rows


def mean(values):
    values = [v for v in values if v is not None]
    return round(sum(values) / len(values), 1) if values else None


def cell_keys(cells: list[str]):
    for c in cells:
        v, r, m = c.split(",")
        yield c, (float(v), float(r), int(m))


def table(rows: list[dict], args) -> list[str]:
    header = ["variant", "policy", "seeds", *args.cells, "mean", f"reward/step {args.reward_cell}", "train wall s",
              "env steps", "steps/s",
              "counterfactuals us/step", "overrides"]
    body = []
    for row in rows:
        values = [row["cells"].get(c) for c in args.cells]
        shown = [f"{v:g}" if v is not None else "-" for v in values]
        spread = [row["cells"].get(c + " range") for c in args.cells]
        shown = [s if not sp or sp[0] == sp[1] else f"{s} ({sp[0]:g}-{sp[1]:g})" for s, sp in zip(shown, spread)]
        known = [v for v in values if v is not None]
        body.append([row["variant"], row["policy"], row["seeds"], *shown,
                     f"{sum(known) / len(known):.1f}" if known else "-",
                     row["reward_per_step"].get(args.reward_cell, "-"), row.get("train_wall_s", ""),
                     row.get("env_steps", ""), row.get("steps_per_s", ""), row.get("counterfactual_us_per_step") or "",
                     f"`{row['overrides']}`" if row["overrides"] else "(paper one-step)"])
    return [f"# Screen: {args.episodes} training episodes, escape % on {args.eval_episodes} paired episodes a cell "
            f"(mean over seeds {args.seeds}, range in brackets)", "", *markdown_table(header, body)]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--variant", nargs="+", action="append", required=True, metavar=("LABEL", "OVERRIDE"),
                        help="a label and its cep.train overrides")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--episodes", type=int, default=300, help="training episodes")
    parser.add_argument("--eval-episodes", type=int, default=300)
    parser.add_argument("--cells", nargs="+", default=SCREEN_CELLS, help="V',R',pursuers")
    parser.add_argument("--reward-cell", default="1.5,1.5,30", help="the cell whose reward per step is shown")
    parser.add_argument("--out", type=Path, default=ROOT / "outputs" / "screen")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--analyse-only", action="store_true")
    args = parser.parse_args(argv)
    args.out = args.out.resolve()
    variants = {v[0]: v[1:] for v in args.variant}
    if not args.analyse_only:
        (args.out / "pfm").mkdir(parents=True, exist_ok=True)
        jobs = [(label, overrides, seed) for seed in args.seeds for label, overrides in variants.items()]
        steps = [Step("pfm", lambda: evaluate_cells(None, ["agent=planner"], args.cells, args.eval_episodes,
                                                   args.out / "pfm"))]
        steps += [Step(f"{label}_{seed}", lambda job=(label, overrides, seed): train_and_screen(*job, args))
                  for label, overrides, seed in jobs]
        run_steps(steps, args.jobs, lambda step: step() or 0.0)
    rows = summarise(args, variants)
    lines = table(rows, args)
    (args.out / "screen.md").write_text("\n".join(lines) + "\n")
    (args.out / "screen.json").write_text(json.dumps(rows, indent=2))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
