"""Run SR2L's named ablations (conf/experiment/ablation/*.yaml, one knob each) beside the default; tabulate them.

    python scripts/studies/ablations.py           # 100 training episodes each, seed 0, 1000-episode evaluations
    python scripts/studies/ablations.py --seeds 0 1 2 --out outputs/ablations --policy actor

Each run is a ``cep.train`` job of one Hydra multirun (joblib); re-running skips finished runs.
Writes ``<out>/ablations.md`` and ``ablations.json``: escape / capture rates and escape time of the
final evaluation (``eval.policy``: deployed or the actor alone), and the training time.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from cep.agents.policies import SR2L_MODES
from cep.analysis.report import ablation_rows, ablation_table, collect_results
from cep.runs.scheduler import command, run_command

ROOT = Path(__file__).resolve().parents[2]


def sweep(args, experiments: list[str] | None) -> None:
    """One multirun of cep.train: the ablations of ``experiments``, or the default (None), every seed."""
    choice = ["experiment=" + ",".join(experiments)] if experiments else []
    subdir = "${hydra:runtime.choices.experiment}" if experiments else "default"
    cmd = command("cep.train", "-m", "hydra/launcher=joblib", f"hydra.launcher.n_jobs={args.jobs}",
                  "agent=sr2l", *choice, "seed=" + ",".join(map(str, args.seeds)), f"train.episodes={args.episodes}",
                  f"eval.episodes={args.eval_episodes}", f"eval.policy={args.policy}", "train.progress_bar=false",
                  "train.checkpoint_every=0", f"hydra.sweep.dir={args.out}",
                  f"hydra.sweep.subdir={subdir}/seed${{seed}}")
    run_command(cmd, ROOT)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--eval-episodes", type=int, default=1000)
    parser.add_argument("--policy", choices=SR2L_MODES, default="deployed")
    parser.add_argument("--out", type=Path, default=ROOT / "outputs" / "ablations")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    ablations = sorted(f"ablation/{p.stem}" for p in (ROOT / "conf" / "experiment" / "ablation").glob("*.yaml"))
    sweep(args, None)
    sweep(args, ablations)
    found = collect_results(args.out, "metrics.json")
    runs = {name: [r for r in found if Path(r["dir"]).parent.relative_to(args.out).as_posix() == name]
            for name in ["default", *ablations]}
    rows = ablation_rows(runs)
    lines = ablation_table(rows, f"SR2L's ablations against the default: {args.episodes} training episodes, the "
                                 f"{args.policy} policy on {args.eval_episodes} episodes of the tuning bank")
    (args.out / "ablations.md").write_text("\n".join(lines) + "\n")
    (args.out / "ablations.json").write_text(json.dumps(rows, indent=2))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
