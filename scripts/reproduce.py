"""Reproduce the paper's results on the held-out test bank, in one command, into ``results/paper/``.

    python scripts/reproduce.py --seeds 0 1 2             # the headline: hours on 2 cores, resumable
    python scripts/reproduce.py --seeds 0 --actor-seeds 0 --episodes 200 --out outputs/quick   # a quick look
    python scripts/reproduce.py --launcher slurm --launcher-arg hydra.launcher.partition=<p> --jobs 32

Every training and evaluation is a cep command (``python -m cep.train -m``, ``python -m cep.evaluate -m``) through the
chosen Hydra launcher (``basic`` in this process, ``joblib``, ``local_cluster`` or ``slurm`` through submitit); the
steps run ``--jobs`` at a time, each as soon as the training it needs has finished (:mod:`cep.runs.scheduler`). A step
whose results exist is skipped, so the command continues an interrupted reproduction.

1. Training: SR2L with the package defaults (what ``python -m cep.train`` trains) on ``--actor-seeds``, IAC on
   ``--seeds``, ``experiment=study/actor_alone`` on ``--actor-seeds``; each run's actor alone is evaluated every 5
   episodes on the test bank's first 100 episodes (Fig. 5's second metric; it changes nothing the run learns).
2. Table 1 on the test bank (``eval.bank=test``, ``--episodes`` a cell, the same episodes for every policy): PFM; SR2L
   deployed (``--seeds``); SR2L's actor alone and study/actor_alone's actor alone (``--actor-seeds``); IAC.
3. Generalisation: SR2L deployed (the first seed) and PFM in the four arenas, on the test bank.
4. The report in ``--out``: table1.md and .csv (every policy, seed and cell against PFM on the same episodes),
   headline.md and .json (the README's table), default_cell.md, generalisation.md, convergence.json and Fig. 5, Figs.
   3, 4 and 6, escape.gif, commands.md, PROVENANCE.json (commit, command, machine, versions, banks, wall times).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import subprocess
import sys
import time
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Callable

from cep.agents.policies import load_policy
from cep.analysis.convergence import DURING_TRAINING, convergence_summary
from cep.analysis.figures import episode_figures, monte_carlo_figure
from cep.analysis.report import (add_paired, collect_cells, collect_results, default_cell_table, generalisation_table,
                                 headline, headline_table, table1_rows, write_table1)
from cep.runs.banks import named_bank
from cep.runs.config import load_run_config, quote_override
from cep.runs.episodes import read_episodes
from cep.runs.records import code_version
from cep.runs.scheduler import Step, run_steps

ROOT = Path(__file__).resolve().parents[1]
COMMANDS: list[str] = []
#: the report's policies, in the headline's order: name -> its name in the headline
SHORT = {"sr2l": "SR2L deployed", "sr2l_actor": "SR2L's actor alone", "actor_alone": "the best actor alone",
         "iac": "IAC", "pfm": "PFM"}
#: the report's policies: name -> what it is
POLICIES = {"sr2l": "SR2L deployed (actor + scaffold): what `python -m cep.train` trains",
            "sr2l_actor": "that run's actor alone",
            "actor_alone": "the actor alone of `experiment=study/actor_alone`, the best actor-alone configuration",
            "iac": "IAC: SAC on the same observation and nets, no scaffold",
            "pfm": "PFM, the potential-field planner (k_b = 10), no training"}
#: the trainings behind the policies: agent, its overrides
TRAININGS = {"sr2l": ("sr2l", []), "iac": ("iac", []), "actor_alone": ("sr2l", ["experiment=study/actor_alone"])}
DEFAULT_CELL = (1.5, 1.5, 30)
VERSIONED = ("numpy", "numba", "torch", "stable-baselines3", "gymnasium", "pymunk", "shapely", "scipy", "rliable",
             "hydra-core", "omegaconf")


class StepLog:
    """``<work>/steps.json``: for every step that ran to its end, the code it ran and when; a later invocation that
    skips a step's finished work keeps the record of the run that did it."""

    def __init__(self, work: Path):
        self.path = work / "steps.json"
        self.steps = json.loads(self.path.read_text()) if self.path.is_file() else {}

    def runner(self, steps: list[Step], finished: dict[str, Callable[[], bool]]) -> Callable:
        """``run`` for the scheduler, recording each step whose results did not all exist before it ran."""
        names = {id(step.command): step.name for step in steps}

        def run_step(cmd) -> float:
            name = names[id(cmd)]
            made_before = finished.get(name, lambda: False)() and name in self.steps
            started = datetime.now(timezone.utc).isoformat(timespec="seconds")
            wall = run(cmd)
            if not made_before:
                self.steps[name] = {"code": code_version(ROOT), "started": started, "wall_s": wall}
                self.path.write_text(json.dumps(self.steps, indent=2) + "\n")
            return wall
        return run_step


def run(cmd: list[str] | Callable[[], object]) -> float:
    """Run one step (a command from the repository root, or a function of this script); returns its wall time."""
    start = time.perf_counter()
    if callable(cmd):
        cmd()
    else:
        shown = ["python" if c == sys.executable else c.replace(f"{ROOT}/", "") for c in cmd]
        COMMANDS.append(" ".join(shlex.quote(c) for c in shown))
        print("+", COMMANDS[-1], flush=True)
        subprocess.run(cmd, cwd=ROOT, check=True, env={**os.environ, "HYDRA_FULL_ERROR": "1"})
    return round(time.perf_counter() - start, 1)


def cep(*args: str) -> list[str]:
    return [sys.executable, "-m", *args]


def training_runs(args, work: Path) -> dict[tuple[str, int], Path]:
    """(training, seed) -> the run folder it trains into."""
    seeds = {"sr2l": args.actor_seeds, "iac": [] if args.no_iac else args.seeds, "actor_alone": args.actor_seeds}
    return {(name, seed): work / "runs" / f"{name}_seed{seed}" for name in TRAININGS for seed in seeds[name]}


def evaluated_policies(args, runs: dict) -> dict[tuple[str, int | None], tuple[list[str], str | None]]:
    """(policy, seed) -> (its cep.evaluate arguments, the training it needs); seed None: PFM, not trained."""
    policies = {("pfm", None): (["agent=planner", "planner=pfm"], None)}
    for seed in args.seeds:
        policies["sr2l", seed] = (["agent=sr2l", f"model={runs['sr2l', seed]}", "eval.policy=deployed"],
                                  f"train_sr2l_seed{seed}")
    for seed in args.actor_seeds:
        for name, training in (("sr2l_actor", "sr2l"), ("actor_alone", "actor_alone")):
            policies[name, seed] = (["agent=sr2l", f"model={runs[training, seed]}", "eval.policy=actor"],
                                    f"train_{training}_seed{seed}")
    if not args.no_iac:
        for seed in args.seeds:
            policies["iac", seed] = (["agent=iac", f"model={runs['iac', seed]}"], f"train_iac_seed{seed}")
    return policies


def sweep_dir(work: Path, label: str, seed: int | None) -> Path:
    return work / "table1" / label / ("" if seed is None else f"seed{seed}")


def launcher(args) -> list[str]:
    return [f"hydra/launcher={args.launcher}", *args.launcher_arg]


def reproduction_steps(args, runs: dict, policies: dict, work: Path, out: Path) -> list[Step]:
    """Every training, sweep and figure, the long ones first: a sweep needs only its own policy's training, so the
    planner's sweeps fill a core that a finished training frees."""
    steps = []
    for (name, seed), folder in sorted(runs.items(), key=lambda item: item[0][0] != "actor_alone"):
        agent, overrides = TRAININGS[name]
        steps.append(Step(f"train_{name}_seed{seed}", cep(
            "cep.train", "-m", f"agent={agent}", f"seed={seed}", *overrides, *DURING_TRAINING, "eval.bank=test",
            "train.progress_bar=false", *args.train_overrides, *launcher(args),
            f"hydra.sweep.dir={quote_override(folder.parent)}", f"hydra.sweep.subdir={folder.name}")))
    cells = [f"pursuers={','.join(map(str, args.pursuers))}", f"ratios={','.join(args.ratios)}"]  # the sweep's own
    on_test_bank = ["eval.bank=test", f"eval.episodes={args.episodes}", *launcher(args)]
    slowest_first = ("sr2l", "iac", "actor_alone", "sr2l_actor", "pfm")  # the scaffold's estimates; IAC's long episodes
    for (label, seed), (chosen, trained) in sorted(policies.items(), key=lambda item: slowest_first.index(item[0][0])):
        steps.append(Step(f"table1_{label}" + ("" if seed is None else f"_seed{seed}"), cep(
            "cep.evaluate", "-m", "sweep=table1", *chosen, *on_test_bank, *cells,
            f"hydra.sweep.dir={quote_override(sweep_dir(work, label, seed))}"), (trained,) if trained else ()))
    first = args.seeds[0]
    for label, seed in (("sr2l", first), ("pfm", None)):
        chosen, trained = policies[label, seed]
        steps.append(Step(f"generalisation_{label}", cep(
            "cep.evaluate", "-m", "sweep=generalisation", *chosen, *on_test_bank,
            f"arena={','.join(args.arenas)}",
            f"hydra.sweep.dir={quote_override(work / 'generalisation' / label)}"), (trained,) if trained else ()))
    steps.append(Step("episode_figures", lambda: episode_figures_of(runs["sr2l", first], out),
                      (f"train_sr2l_seed{first}",)))
    return steps


def finished_steps(args, runs: dict, policies: dict, work: Path) -> dict[str, Callable[[], bool]]:
    """Step name -> whether its results all exist (a finished training's metrics.json, every cell's result)."""
    cells = len(args.pursuers) * len(args.ratios)
    out = {f"train_{name}_seed{seed}": (lambda f=folder: (f / "metrics.json").is_file())
           for (name, seed), folder in runs.items()}
    for label, seed in policies:
        folder = sweep_dir(work, label, seed)
        out[f"table1_{label}" + ("" if seed is None else f"_seed{seed}")] = \
            lambda f=folder: len(list(f.glob("*/evaluation.json"))) >= cells
    for label in ("sr2l", "pfm"):
        out[f"generalisation_{label}"] = lambda f=work / "generalisation" / label: \
            len(list(f.glob("*/evaluation.json"))) >= len(args.arenas)
    return out


def episode_figures_of(run_dir: Path, out: Path) -> dict:
    """Figs. 3-4 and the GIF of the deployed SR2L run ``run_dir``, from the test bank's first escaping episode."""
    import torch

    torch.set_num_threads(1)
    trained = load_run_config(run_dir)
    return episode_figures(trained.env_kwargs(), load_policy(run_dir, "deployed"), out, named_bank("test"),
                           "SR2L evader (deployed)")


def provenance(args, argv: list[str], started: str, timing: dict, work: Path, steps: dict) -> dict:
    versions = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return {"commit": code_version(ROOT), "steps": steps,
            "command": "python scripts/reproduce.py " + " ".join(shlex.quote(a) for a in argv),
            "started": started, "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "machine": {"node": platform.node(), "processor": platform.processor() or platform.machine(),
                        "cpus": os.cpu_count(), "system": platform.platform()},
            "versions": versions,
            "banks": {"test": {"first_seed": named_bank("test"), "episodes_per_cell": args.episodes},
                      "training": "seed s plays reset(seed=(s + 1) * 2^24 + k) (cep.runs.banks)"},
            "seeds": {"seeds": args.seeds, "actor_seeds": args.actor_seeds}, "launcher": args.launcher,
            "jobs": args.jobs, "work": str(work), "wall_s": timing}


def write_report(args, runs: dict, policies: dict, work: Path, out: Path) -> None:
    sweeps = {key: collect_cells(sweep_dir(work, *key)) for key in policies}
    rows = [row for (label, seed), cells in sweeps.items() for row in table1_rows({label: cells}, seed)]
    add_paired(rows, "pfm")
    write_table1(rows, out, POLICIES)
    heads = headline(rows, DEFAULT_CELL, SHORT)
    (out / "headline.json").write_text(json.dumps(heads, indent=2) + "\n")
    (out / "headline.md").write_text("\n".join(headline_table(heads)) + "\n")
    (out / "default_cell.md").write_text("\n".join(default_cell_table(rows, DEFAULT_CELL)) + "\n")
    generalisation = {label: collect_results(work / "generalisation" / label) for label in ("sr2l", "pfm")}
    (out / "generalisation.md").write_text("\n".join(generalisation_table(generalisation)) + "\n")
    first = args.seeds[0]
    mc = {"SR2L": ("sr2l", first), "SR2L actor": ("sr2l_actor", args.actor_seeds[0]), "PFM": ("pfm", None)}
    if not args.no_iac:
        mc["IAC"] = ("iac", first)
    monte_carlo_figure({name: read_episodes(Path(sweeps[key][DEFAULT_CELL]["dir"]) / "episodes.csv")
                        for name, key in mc.items() if DEFAULT_CELL in sweeps[key]}, out / "fig6_monte_carlo.png")
    curves = {"sr2l": [runs["sr2l", s] for s in args.seeds if ("sr2l", s) in runs],
              "iac": [runs["iac", s] for s in args.seeds if ("iac", s) in runs]}
    convergence_summary(out, {a: r for a, r in curves.items() if r}, level=args.level)
    (out / "commands.md").write_text("# The commands of this reproduction, in order\n\n```bash\n" +
                                     "\n".join(COMMANDS) + "\n```\n")


def argument_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "paper", help="the report folder")
    parser.add_argument("--work", type=Path, default=ROOT / "outputs" / "reproduce", help="runs and sweeps")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="training seeds of every policy")
    parser.add_argument("--actor-seeds", type=int, nargs="+", default=None,
                        help="training seeds of the actor-alone rows (default: --seeds and two more)")
    parser.add_argument("--episodes", type=int, default=1000, help="test-bank episodes per cell")
    parser.add_argument("--pursuers", type=int, nargs="+", default=[10, 20, 30, 40, 50], help="Table 1's columns")
    parser.add_argument("--ratios", nargs="+", default=["v1_r1", "v1_r2", "v15_r15", "v2_r1", "v2_r2"],
                        help="Table 1's rows (conf/ratios/)")
    parser.add_argument("--arenas", nargs="+", default=["rect200", "circle", "l_shape", "star"],
                        help="the generalisation's arenas (conf/arena/)")
    parser.add_argument("--level", type=float, default=0.9, help="Fig. 5: the actor-alone escape rate to reach")
    parser.add_argument("--no-iac", action="store_true", help="train and evaluate no IAC")
    parser.add_argument("--jobs", type=int, default=2, help="steps at a time")
    parser.add_argument("--launcher", default="basic", choices=["basic", "joblib", "local_cluster", "slurm"],
                        help="the Hydra launcher of every step (slurm and local_cluster: submitit)")
    parser.add_argument("--launcher-arg", action="append", default=[], metavar="KEY=VALUE",
                        help="a launcher override, e.g. hydra.launcher.partition=gpu (repeat for more)")
    parser.add_argument("train_overrides", nargs="*", help="cep.train overrides of every training")
    return parser


def main(argv=None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = argument_parser().parse_args(argv)
    if args.actor_seeds is None:
        args.actor_seeds = list(dict.fromkeys([*args.seeds, *range(max(args.seeds) + 1, max(args.seeds) + 3)]))
    missing = [s for s in args.seeds if s not in args.actor_seeds]
    if missing:
        sys.exit(f"reproduce: --seeds {missing} must be among --actor-seeds (SR2L deployed and its actor share runs)")
    work, out = args.work.resolve(), args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    work.mkdir(parents=True, exist_ok=True)
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    runs = training_runs(args, work)
    policies = evaluated_policies(args, runs)
    start = time.perf_counter()
    steps = reproduction_steps(args, runs, policies, work, out)
    log = StepLog(work)
    timing = {f"{name}_s": wall for name, wall in run_steps(
        steps, args.jobs, log.runner(steps, finished_steps(args, runs, policies, work))).items()}
    write_report(args, runs, policies, work, out)
    timing["reproduction_s"] = round(time.perf_counter() - start, 1)
    (out / "PROVENANCE.json").write_text(json.dumps(provenance(args, argv, started, timing, work, log.steps),
                                                    indent=2) + "\n")
    print((out / "headline.md").read_text())


if __name__ == "__main__":
    main()
