"""Reproduce the paper's results in one command and write the report.

    python scripts/reproduce.py                          # seed 0: SR2L and IAC training, Table 1 (SR2L deployed, its
                                                         #   actor alone, PFM, IAC), generalisation, figures
    python scripts/reproduce.py --seeds 0 1 2            # the headline: every trained policy over 3 training seeds
    python scripts/reproduce.py --episodes 200           # fewer evaluation episodes per cell (quick look)
    python scripts/reproduce.py --no-iac                 # without IAC's column
    python scripts/reproduce.py --sr2l-overrides agent.scaffold.beta=10 -- train.episodes=300    # a variant

Steps (each skipped when its results exist, so an interrupted reproduction continues), ``--jobs`` at a time,
each as soon as the training it needs has finished (:mod:`cep.runs.scheduler`):
1. train SR2L and IAC on the default environment (``cep.train``) into ``<work>/<agent>_seed<k>``;
2. Table 1: ``cep.evaluate -m sweep=table1`` for each policy and seed into
   ``<work>/table1/<label>/seed<k>`` (PFM, which learns nothing, once into ``<work>/table1/pfm``);
3. generalisation: ``cep.evaluate -m sweep=generalisation`` for SR2L (the first seed) and PFM;
4. the report in ``<report>``: table1.md/csv (a row per policy, seed and cell), default_cell.md,
   generalisation.md, figures, timing.json, commands.md.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

from cep.agents.policies import load_policy
from cep.analysis.figures import episode_figures, monte_carlo_figure
from cep.analysis.report import (collect_cells, collect_results, default_cell_table, generalisation_table,
                                 table1_rows, write_table1)
from cep.runs.config import load_run_config
from cep.runs.episodes import read_episodes
from cep.runs.scheduler import Step, run_steps

ROOT = Path(__file__).resolve().parents[1]
COMMANDS: list[str] = []


def run(cmd: list[str] | Callable[[], object]) -> float:
    """Run one step (a command, from the repository root, or a function of this script); returns its wall time."""
    start = time.perf_counter()
    if callable(cmd):
        cmd()
    else:
        shown = ["python" if c == sys.executable else c.replace(f"{ROOT}/", "") for c in cmd]
        COMMANDS.append(" ".join(shlex.quote(c) for c in shown))
        print("+", COMMANDS[-1], flush=True)
        subprocess.run(cmd, cwd=ROOT, check=True)
    return round(time.perf_counter() - start, 1)


def cep(*args: str) -> list[str]:
    return [sys.executable, "-m", *args]


def training_runs(args, work: Path) -> dict[tuple[str, int], Path]:
    """(agent, training seed) -> the run folder it trains into."""
    agents = ["sr2l"] + ([] if args.no_iac else ["iac"])
    return {(agent, seed): work / f"{agent}_seed{seed}" for seed in args.seeds for agent in agents}


def evaluated_policies(args, runs: dict) -> dict[tuple[str, int | None], list[str]]:
    """(label, training seed) -> the evaluate arguments of that policy (seed None: PFM, which is not trained)."""
    policies: dict[tuple[str, int | None], list[str]] = {("pfm", None): ["agent=pfm"]}
    for seed in args.seeds:
        sr2l_run = runs["sr2l", seed]
        policies["sr2l", seed] = ["agent=sr2l", f"model={sr2l_run}", "eval.policy=deployed"]
        policies["sr2l_actor", seed] = ["agent=sr2l", f"model={sr2l_run}", "eval.policy=actor"]
        if not args.no_iac:
            policies["iac", seed] = ["agent=iac", f"model={runs['iac', seed]}"]
    return policies


def sweep_dir(work: Path, label: str, seed: int | None) -> Path:
    return work / "table1" / label / ("" if seed is None else f"seed{seed}")


def episode_figures_of(run_dir: Path, report: Path) -> Callable[[], object]:
    """Figs. 3-4 of the deployed SR2L run ``run_dir``, as a step (one episode: one torch thread is plenty)."""
    def draw():
        import torch

        torch.set_num_threads(1)
        trained = load_run_config(run_dir)
        episode_figures(trained.env_kwargs(), load_policy(run_dir, "deployed"), report, trained.eval.first_seed,
                        "SR2L evader (deployed)")
    return draw


def reproduction_steps(args, runs: dict, policies: dict, work: Path, report: Path) -> list[Step]:
    """Every training, sweep and episode figure, the long ones first: a sweep needs only its own policy's training,
    so the planner's sweeps fill a core that a finished training frees. Each sweep plays its cells one after another
    (the basic launcher): the steps, not the cells, share the cores."""
    steps = [Step(f"train_{agent}_seed{seed}", cep(
        "cep.train", f"agent={agent}", f"seed={seed}", "train.progress_bar=false", *args.train_overrides,
        *(args.sr2l_overrides if agent == "sr2l" else []), f"hydra.run.dir={run}"))
        for (agent, seed), run in runs.items()]
    sequential = ["hydra/launcher=basic", f"eval.episodes={args.episodes}"]
    slowest_first = ("sr2l", "iac", "sr2l_actor", "pfm")  # the deployed scaffold's estimates; IAC's longer episodes
    for (label, seed), chosen in sorted(policies.items(), key=lambda item: slowest_first.index(item[0][0])):
        trained = () if seed is None else (f"train_{'iac' if label == 'iac' else 'sr2l'}_seed{seed}",)
        steps.append(Step(f"table1_{label}" + ("" if seed is None else f"_seed{seed}"), cep(
            "cep.evaluate", "-m", "sweep=table1", *chosen, *sequential,
            f"hydra.sweep.dir={sweep_dir(work, label, seed)}"), trained))
    first = args.seeds[0]
    for label, seed in (("sr2l", first), ("pfm", None)):
        trained = () if seed is None else (f"train_sr2l_seed{seed}",)
        steps.append(Step(f"generalisation_{label}", cep(
            "cep.evaluate", "-m", "sweep=generalisation", *policies[label, seed], *sequential,
            f"hydra.sweep.dir={work / 'generalisation' / label}"), trained))
    steps.append(Step("episode_figures", episode_figures_of(runs["sr2l", first], report), (f"train_sr2l_seed{first}",)))
    return steps


def argument_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--work", type=Path, default=ROOT / "outputs" / "reproduce", help="runs and sweeps")
    parser.add_argument("--report", type=Path, default=ROOT / "outputs" / "report", help="the report folder")
    parser.add_argument("--episodes", type=int, default=1000, help="evaluation episodes per cell")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="training seeds")
    parser.add_argument("--no-iac", action="store_true", help="train and evaluate no IAC")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--sr2l-overrides", nargs="*", default=[], help="cep.train overrides for the SR2L runs only "
                        "(e.g. its scaffold's keys); end the list with --")
    parser.add_argument("train_overrides", nargs="*", help="cep.train overrides for every training run")
    return parser


def main(argv=None) -> None:
    args = argument_parser().parse_args(argv)
    work, report = args.work.resolve(), args.report.resolve()
    report.mkdir(parents=True, exist_ok=True)
    runs = training_runs(args, work)
    policies = evaluated_policies(args, runs)
    first = args.seeds[0]
    start = time.perf_counter()
    timing = {f"{name}_s": wall for name, wall in run_steps(reproduction_steps(args, runs, policies, work, report),
                                                             args.jobs, run).items()}
    sweeps = {key: collect_cells(sweep_dir(work, *key)) for key in policies}
    rows = [row for (label, seed), cells in sweeps.items() for row in table1_rows({label: cells}, seed)]
    write_table1(rows, report)
    generalisation = {label: collect_results(work / "generalisation" / label) for label in ("sr2l", "pfm")}
    (report / "generalisation.md").write_text("\n".join(generalisation_table(generalisation)) + "\n")

    sr2l_run = runs["sr2l", first]
    trained = load_run_config(sr2l_run)
    default_cell = (float(trained.speed_ratio), float(trained.sensing_ratio), int(trained.pursuers))  # trained in
    (report / "default_cell.md").write_text("\n".join(default_cell_table(rows, default_cell)) + "\n")
    monte_carlo_figure({label.upper(): read_episodes(Path(sweeps[label, seed][default_cell]["dir"]) / "episodes.csv")
                        for label, seed in policies if seed in (first, None)}, report / "fig6_monte_carlo.png")

    train_metrics = json.loads((sr2l_run / "metrics.json").read_text())
    timing["reproduction_s"] = round(time.perf_counter() - start, 1)  # with the report and figures
    timing["note"] = ("wall seconds of each step of this invocation, run --jobs at a time as their inputs are ready "
                      "(so they overlap); reproduction_s: the whole, from the first step to the report; a step whose "
                      "results existed (a finished run, evaluated cells) was skipped and took only its start-up")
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
