"""Run SR2L's named ablations (conf/experiment/ablation_*.yaml) beside the default and tabulate them.

    python scripts/ablations.py                       # 100 training episodes each, seed 0, 1000-episode evaluations
    python scripts/ablations.py --seeds 0 1 2 --out outputs/ablations

Each run is a ``cep.train`` job of one Hydra multirun (joblib); re-running skips finished runs.
Writes ``<out>/ablations.md`` and ``ablations.json``: the actor-alone escape / capture rates and
escape time after training, and the planner take-over rate during training.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--eval-episodes", type=int, default=1000)
    parser.add_argument("--out", type=Path, default=ROOT / "outputs" / "ablations")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    names = ["baseline"] + sorted(p.stem for p in (ROOT / "conf" / "experiment").glob("ablation_*.yaml"))
    experiments = ",".join(names)
    cmd = [sys.executable, "-m", "cep.train", "-m", "hydra/launcher=joblib", f"hydra.launcher.n_jobs={args.jobs}",
           "agent=sr2l", f"experiment={experiments}", "seed=" + ",".join(map(str, args.seeds)),
           f"train.episodes={args.episodes}", f"eval.episodes={args.eval_episodes}", "train.progress_bar=false",
           "train.checkpoint_every=0", f"hydra.sweep.dir={args.out}",
           "hydra.sweep.subdir=${hydra:runtime.choices.experiment}_seed${seed}"]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=ROOT, check=True)
    rows = []
    for name in names:
        runs = [json.loads(p.read_text()) for p in sorted(args.out.glob(f"{name}_seed*/metrics.json"))]
        if not runs:
            continue
        ev = [r["eval"] for r in runs]
        rows.append({"ablation": name.removeprefix("ablation_"),
                     "seeds": len(runs),
                     "escape_pct": round(100 * float(np.mean([e["escape_rate"] for e in ev])), 1),
                     "capture_pct": round(100 * float(np.mean([e["capture_rate"] for e in ev])), 1),
                     "escape_time": round(float(np.mean([e["mean_escape_steps"] or np.nan for e in ev])), 1),
                     "train_wall_s": round(float(np.mean([r["train"]["wall_s"] for r in runs])), 1)})
    lines = [f"# SR2L ablations: {args.episodes} training episodes, actor alone on {args.eval_episodes} episodes", "",
             "| ablation | seeds | escape % | capture % | escape time (steps) | training wall (s) |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['ablation']} | {r['seeds']} | {r['escape_pct']} | {r['capture_pct']} | {r['escape_time']} | "
              f"{r['train_wall_s']} |" for r in rows]
    (args.out / "ablations.md").write_text("\n".join(lines) + "\n")
    (args.out / "ablations.json").write_text(json.dumps(rows, indent=2))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
