"""Reproduce the paper's results in one command and write the report.

    python scripts/reproduce.py                          # SR2L training, Table 1 for SR2L and PFM, figures
    python scripts/reproduce.py --iac-run <run folder>   # also IAC's Table 1 column and its Fig. 6 line
    python scripts/reproduce.py --episodes 200           # fewer evaluation episodes per cell (quick look)

Steps (each skipped when its results exist, so an interrupted reproduction continues):
1. train SR2L on the default environment (``cep.train``, seed 0) into ``<work>/sr2l_train``;
2. Table 1: ``cep.evaluate -m experiment=table1`` for SR2L and PFM (and IAC), joblib in parallel;
3. generalisation: SR2L and PFM in rect200, circle, l_shape and star;
4. the report in ``<report>``: table1.md/csv, generalisation.md, figures, timing.json, commands.md.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS: list[str] = []


def run(cmd: list[str]) -> float:
    """Run one step from the repository root; returns its wall time."""
    shown = ["python" if c == sys.executable else c.replace(f"{ROOT}/", "") for c in cmd]
    COMMANDS.append(" ".join(shlex.quote(c) for c in shown))
    print("+", COMMANDS[-1], flush=True)
    start = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, check=True)
    return round(time.perf_counter() - start, 1)


def cep(*args: str) -> list[str]:
    return [sys.executable, "-m", *args]


def generalisation_table(work: Path, agents: list[str], out: Path) -> Path:
    lines = ["# Generalisation: the rect200-trained policy in other arenas (1000 episodes each)", "",
             "| arena | " + " | ".join(f"{a}: escape % | {a}: capture % | {a}: time" for a in agents) + " |",
             "|---|" + "---|---|---|" * len(agents)]
    for arena in ("rectangle", "circle", "l_shape", "star"):
        cells = []
        for agent in agents:
            path = work / "generalisation" / agent / arena / "evaluation.json"
            if not path.is_file():
                cells += ["-", "-", "-"]
                continue
            m = json.loads(path.read_text())["metrics"]
            t = "-" if m["mean_escape_steps"] is None else f"{m['mean_escape_steps']:.1f}"
            cells += [f"{100 * m['escape_rate']:.1f}", f"{100 * m['capture_rate']:.1f}", t]
        lines.append(f"| {arena} | " + " | ".join(cells) + " |")
    path = out / "generalisation.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--work", type=Path, default=ROOT / "outputs" / "reproduce", help="runs and sweeps")
    parser.add_argument("--report", type=Path, default=ROOT / "outputs" / "report", help="the report folder")
    parser.add_argument("--episodes", type=int, default=1000, help="evaluation episodes per cell")
    parser.add_argument("--train-episodes", type=int, default=100, help="SR2L's training budget")
    parser.add_argument("--iac-run", type=Path, help="a trained IAC run folder to evaluate beside SR2L")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    work, report = args.work.resolve(), args.report.resolve()
    report.mkdir(parents=True, exist_ok=True)
    timing: dict = {}
    sr2l_run = work / "sr2l_train"
    timing["sr2l_training_s"] = run(cep("cep.train", "agent=sr2l", f"train.episodes={args.train_episodes}",
                                        f"hydra.run.dir={sr2l_run}"))
    models = {"sr2l": sr2l_run, "pfm": None}
    if args.iac_run:
        models["iac"] = args.iac_run.resolve()
    launcher = ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={args.jobs}"]
    for agent, model in models.items():
        extra = [f"model={model}"] if model else []
        timing[f"{agent}_table1_s"] = run(cep("cep.evaluate", "-m", "experiment=table1", f"agent={agent}", *extra,
                                              f"eval.episodes={args.episodes}", *launcher,
                                              f"hydra.sweep.dir={work / 'table1' / agent}"))
    for agent in ("sr2l", "pfm"):
        extra = [f"model={models[agent]}"] if models[agent] else []
        timing[f"{agent}_generalisation_s"] = run(cep("cep.evaluate", "-m", "experiment=generalisation",
                                                      f"agent={agent}", *extra, f"eval.episodes={args.episodes}",
                                                      *launcher, f"hydra.sweep.dir={work / 'generalisation' / agent}"))
    sweeps = [f"{agent}={work / 'table1' / agent}" for agent in models]
    run([sys.executable, "scripts/table1.py", "--sweep", *sweeps, "--out", str(report)])
    default_cell = "V1.5_R1.5_m30"
    run([sys.executable, "scripts/figures.py", "--sr2l", str(sr2l_run), "--out", str(report), "--mc",
         *[f"{agent}={work / 'table1' / agent / default_cell}" for agent in models]])
    generalisation_table(work, ["sr2l", "pfm"], report)
    train_metrics = json.loads((sr2l_run / "metrics.json").read_text())
    timing["sr2l_reproduction_s"] = timing["sr2l_training_s"] + timing["sr2l_table1_s"]
    timing["sr2l_training_inside_s"] = train_metrics["train"]["wall_s"]
    (report / "timing.json").write_text(json.dumps(timing, indent=2))
    (report / "sr2l_metrics.json").write_text(json.dumps(train_metrics, indent=2))
    for name in ("training_curve.png", "config.yaml"):
        (report / f"sr2l_{name}").write_bytes((sr2l_run / name).read_bytes())
    (report / "commands.md").write_text("# The commands of this report, in order\n\n```bash\n" +
                                        "\n".join(COMMANDS) + "\n```\n")
    print(json.dumps(timing, indent=2))


if __name__ == "__main__":
    main()
