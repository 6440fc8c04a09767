"""Reproduce the paper's results in one command and write the report.

    python scripts/reproduce.py                          # SR2L training, Table 1 (SR2L deployed and actor alone,
                                                         #   PFM), generalisation, figures
    python scripts/reproduce.py --iac-run <run folder>   # also IAC's Table 1 column and its Fig. 6 line
    python scripts/reproduce.py --episodes 200           # fewer evaluation episodes per cell (quick look)

Steps (each skipped when its results exist, so an interrupted reproduction continues):
1. train SR2L on the default environment (``cep.train``) into ``<work>/sr2l_train``;
2. Table 1: ``cep.evaluate -m experiment=table1`` for each policy, joblib in parallel;
3. generalisation: ``cep.evaluate -m experiment=generalisation`` for SR2L and PFM;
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

from cep.agents.policies import load_policy
from cep.analysis.figures import episode_figures, monte_carlo_figure
from cep.analysis.report import collect_cells, collect_results, generalisation_table, table1_rows, write_table1
from cep.runs.config import load_run_config
from cep.runs.episodes import read_episodes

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


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--work", type=Path, default=ROOT / "outputs" / "reproduce", help="runs and sweeps")
    parser.add_argument("--report", type=Path, default=ROOT / "outputs" / "report", help="the report folder")
    parser.add_argument("--episodes", type=int, default=1000, help="evaluation episodes per cell")
    parser.add_argument("--iac-run", type=Path, help="a trained IAC run folder to evaluate beside SR2L")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("train_overrides", nargs="*", help="cep.train overrides for the SR2L run")
    args = parser.parse_args(argv)
    work, report = args.work.resolve(), args.report.resolve()
    report.mkdir(parents=True, exist_ok=True)
    timing: dict = {}
    sr2l_run = work / "sr2l_train"
    timing["sr2l_training_s"] = run(cep("cep.train", "agent=sr2l", *args.train_overrides,
                                        f"hydra.run.dir={sr2l_run}"))
    # label -> the evaluate arguments of its policy
    policies = {"sr2l": ["agent=sr2l", f"model={sr2l_run}", "eval.policy=deployed"],
                "sr2l_actor": ["agent=sr2l", f"model={sr2l_run}", "eval.policy=actor"],
                "pfm": ["agent=pfm"]}
    if args.iac_run:
        policies["iac"] = ["agent=iac", f"model={args.iac_run.resolve()}"]
    launcher = ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={args.jobs}"]
    for label, chosen in policies.items():
        timing[f"{label}_table1_s"] = run(cep("cep.evaluate", "-m", "experiment=table1", *chosen,
                                              f"eval.episodes={args.episodes}", *launcher,
                                              f"hydra.sweep.dir={work / 'table1' / label}"))
    for label in ("sr2l", "pfm"):
        timing[f"{label}_generalisation_s"] = run(cep("cep.evaluate", "-m", "experiment=generalisation",
                                                      *policies[label], f"eval.episodes={args.episodes}", *launcher,
                                                      f"hydra.sweep.dir={work / 'generalisation' / label}"))
    sweeps = {label: collect_cells(work / "table1" / label) for label in policies}
    write_table1(table1_rows(sweeps), report)
    generalisation = {label: collect_results(work / "generalisation" / label) for label in ("sr2l", "pfm")}
    (report / "generalisation.md").write_text("\n".join(generalisation_table(generalisation)) + "\n")

    trained = load_run_config(sr2l_run)
    default_cell = (float(trained.speed_ratio), float(trained.sensing_ratio), int(trained.pursuers))  # trained in
    episode_figures(trained.env_kwargs(), load_policy(sr2l_run, "deployed"), report, trained.eval.seed,
                    "SR2L evader (deployed)")
    monte_carlo_figure({label.upper(): read_episodes(Path(cells[default_cell]["dir"]) / "episodes.csv")
                        for label, cells in sweeps.items()}, report / "fig6_monte_carlo.png")

    train_metrics = json.loads((sr2l_run / "metrics.json").read_text())
    timing["sr2l_reproduction_s"] = round(sum(v for k, v in timing.items() if k.startswith("sr2l")), 1)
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
