"""Reproduce the paper's results on the held-out test bank, in one command, into ``results/paper/``.

    python scripts/reproduce.py --seeds 0 1 2             # the headline: hours on 2 cores, resumable
    python scripts/reproduce.py --seeds 0 --actor-seeds 0 --episodes 200 --out outputs/quick   # a quick look
    python scripts/reproduce.py --launcher slurm --launcher-arg hydra.launcher.partition=<p> --jobs 32

Every training and evaluation is a cep command (``python -m cep.train -m``, ``python -m cep.evaluate -m``) through the
chosen Hydra launcher (``basic`` in this process, ``joblib``, ``local_cluster`` or ``slurm`` through submitit); the
steps run ``--jobs`` at a time, each as soon as the training it needs has finished (:mod:`cep.runs.scheduler`). A step
whose results exist is skipped, so the command continues an interrupted reproduction.

1. Training: SR2L with the package defaults (what ``python -m cep.train`` trains) and
   ``experiment=study/actor_alone`` on ``--actor-seeds``; IAC on ``--seeds`` twice, at SR2L's budget (100 episodes)
   and at the paper's Monte-Carlo protocol (``--iac-episodes``, 1000); each run's actor alone is evaluated every 5
   episodes on the test bank's first 100 episodes (Fig. 5's second metric; it changes nothing the run learns).
2. Table 1 on the test bank (``eval.bank=test``, ``--episodes`` a cell, the same episodes for every policy): PFM; SR2L
   deployed, SR2L's actor alone and study/actor_alone's actor alone (``--actor-seeds``); both IACs, paired against
   PFM and against SR2L deployed of the same training seed.
3. Generalisation: SR2L deployed (the first seed) and PFM in the four arenas, on the test bank.
4. The report in ``--out``: table1.md and .csv (every policy, seed and cell against PFM on the same episodes),
   headline.md and .json (the README's table), default_cell.md, generalisation.md, convergence.json and Fig. 5, Figs.
   3, 4 and 6, escape.gif, commands.md, PROVENANCE.json (commit, command, machine, versions, banks, wall times).
"""

from __future__ import annotations

import argparse
import json
import platform
import shlex
import sys
import time
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Callable

from cep.agents.policies import load_policy
from cep.analysis.convergence import convergence_summary
from cep.analysis.figures import episode_figures, monte_carlo_figure
from cep.analysis.report import (add_paired, collect_cells, collect_results, default_cell_table, generalisation_table,
                                 headline, headline_table, paired_by_seed, read_table1, table1_rows, verdict_counts,
                                 write_table1)
from cep.runs.banks import named_bank
from cep.runs.command_line import quote_override
from cep.runs.run_files import load_run_config
from cep.runs.episodes import read_episodes
from cep.runs.paper import DEFAULT_CELL, DURING_TRAINING
from cep.runs.records import code_version, copy_file, portable, write_json, write_rows
from cep.runs.scheduler import Step, command, machine, run_command, run_steps

ROOT = Path(__file__).resolve().parents[1]
#: the report's policies, in the headline's order: name -> its name in the headline
SHORT = {"sr2l": "SR2L deployed", "sr2l_actor": "SR2L's actor alone", "actor_alone": "the best actor alone",
         "iac_1000": "IAC, 1000 episodes (the paper's protocol)", "iac": "IAC at SR2L's budget (100 episodes)",
         "pfm": "PFM"}
#: the report's policies: name -> what it is
POLICIES = {"sr2l": "SR2L deployed (actor + scaffold): what `python -m cep.train` trains",
            "sr2l_actor": "that run's actor alone",
            "actor_alone": "the actor alone of `experiment=study/actor_alone`, the best actor-alone configuration",
            "iac_1000": "IAC trained 1000 episodes, as the paper's Monte-Carlo study trains it",
            "iac": "IAC: SAC on the same observation and nets, no scaffold, trained SR2L's 100 episodes",
            "pfm": "PFM, the potential-field planner (k_b = 10), no training"}
#: the trainings behind the policies: agent, its overrides
TRAININGS = {"sr2l": ("sr2l", []), "iac": ("iac", []), "iac_1000": ("iac", []),
             "actor_alone": ("sr2l", ["experiment=study/actor_alone"])}
#: the IAC rows paired against SR2L deployed of the same training seed, besides PFM
AGAINST_SR2L = ("iac_1000", "iac")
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
    if not callable(cmd):
        return run_command(cmd, ROOT, {"HYDRA_FULL_ERROR": "1"})
    start = time.perf_counter()
    cmd()
    return round(time.perf_counter() - start, 1)


def shown(cmd: list[str]) -> str:
    """A step's command as a user types it from the repository root."""
    return " ".join(shlex.quote("python" if c == sys.executable else c.replace(f"{ROOT}/", "")) for c in cmd)


def commands_page(args, work: Path, out: Path, reused: dict) -> str:
    """``commands.md``: every command of the reproduction, in the plan's order, whether it ran in this invocation,
    in an earlier one, or made the rows ``--reuse`` kept (marked with the commit that ran it)."""
    plan = argparse.Namespace(**{**vars(args), "reuse": set()})
    runs = training_runs(plan, work)
    lines = []
    for step in reproduction_steps(plan, runs, evaluated_policies(plan, runs), work, out):
        if not callable(step.command):
            lines.append(shown(step.command) + (f"  # kept: run at {reused[step.name]['code'][:7]}"
                                                if step.name in reused else ""))
    return "# The commands of this reproduction, in order\n\n```bash\n" + "\n".join(lines) + "\n```\n"


cep = command  # a step's command: python -m <args>


#: the policies evaluated from each training: policy -> (training, its cep.evaluate arguments)
EVALUATED = {"sr2l": ("sr2l", ["agent=sr2l", "eval.policy=deployed"]),
             "sr2l_actor": ("sr2l", ["agent=sr2l", "eval.policy=actor"]),
             "actor_alone": ("actor_alone", ["agent=sr2l", "eval.policy=actor"]),
             "iac_1000": ("iac_1000", ["agent=iac"]), "iac": ("iac", ["agent=iac"])}
#: the paper's Monte-Carlo study trains IAC 1000 episodes (cep/reference/headline_claims.md)
IAC_PAPER_EPISODES = 1000


def policy_seeds(args) -> dict[str, list[int]]:
    """Each trained policy -> the training seeds it is evaluated on."""
    iac = [] if args.no_iac else args.seeds
    return {"sr2l": args.actor_seeds, "sr2l_actor": args.actor_seeds, "actor_alone": args.actor_seeds,
            "iac_1000": iac, "iac": iac}


def training_runs(args, work: Path) -> dict[tuple[str, int], Path]:
    """(training, seed) -> the run folder it trains into: each training an evaluated policy needs that is not
    reused (``--reuse``)."""
    needed = {(EVALUATED[policy][0], seed) for policy, seeds in policy_seeds(args).items() for seed in seeds
              if (policy, seed) not in args.reuse}
    return {(name, seed): work / "runs" / f"{name}_seed{seed}" for name in TRAININGS
            for seed in sorted({s for n, s in needed if n == name})}


def evaluated_policies(args, runs: dict) -> dict[tuple[str, int | None], tuple[list[str], str | None]]:
    """(policy, seed) -> (its cep.evaluate arguments, the training it needs); seed None: PFM, not trained. Reused
    policies (``--reuse``) are not evaluated again."""
    policies = {("pfm", None): (["agent=planner", "planner=pfm"], None)}
    for policy, seeds in policy_seeds(args).items():
        training, arguments = EVALUATED[policy]
        for seed in seeds:
            if (policy, seed) not in args.reuse:
                policies[policy, seed] = ([*arguments, f"model={relative(runs[training, seed])}"],
                                          f"train_{training}_seed{seed}")
    return policies


def relative(path: Path) -> Path:
    """``path`` relative to the repository (the steps run there) when it lies inside: no machine's paths in the
    commands and records a reproduction writes."""
    path = path.resolve()
    return path.relative_to(ROOT) if path.is_relative_to(ROOT) else path


def sweep_dir(work: Path, label: str, seed: int | None) -> Path:
    return work / "table1" / label / ("" if seed is None else f"seed{seed}")


def launcher(args) -> list[str]:
    return [f"hydra/launcher={args.launcher}", *args.launcher_arg]


def reproduction_steps(args, runs: dict, policies: dict, work: Path, out: Path) -> list[Step]:
    """Every training, sweep and figure, the long ones first: a sweep needs only its own policy's training, so the
    planner's sweeps fill a core that a finished training frees."""
    steps = []
    longest_first = ("iac_1000", "actor_alone", "sr2l", "iac")
    for (name, seed), folder in sorted(runs.items(), key=lambda item: longest_first.index(item[0][0])):
        agent, overrides = TRAININGS[name]
        if name == "iac_1000":
            overrides = [*overrides, f"train.episodes={IAC_PAPER_EPISODES}"]
        steps.append(Step(f"train_{name}_seed{seed}", cep(
            "cep.train", "-m", f"agent={agent}", f"seed={seed}", *overrides, *DURING_TRAINING, "eval.bank=test",
            "train.progress_bar=false", *args.train_overrides, *launcher(args),
            f"hydra.sweep.dir={quote_override(relative(folder.parent))}", f"hydra.sweep.subdir={folder.name}")))
    cells = [f"pursuers={','.join(map(str, args.pursuers))}", f"ratios={','.join(args.ratios)}"]  # the sweep's own
    on_test_bank = ["eval.bank=test", f"eval.episodes={args.episodes}", *launcher(args)]
    # the scaffold's estimates first, then IAC's long episodes
    slowest_first = ("sr2l", "iac_1000", "iac", "actor_alone", "sr2l_actor", "pfm")
    for (label, seed), (chosen, trained) in sorted(policies.items(), key=lambda item: slowest_first.index(item[0][0])):
        steps.append(Step(f"table1_{label}" + ("" if seed is None else f"_seed{seed}"), cep(
            "cep.evaluate", "-m", "sweep=table1", *chosen, *on_test_bank, *cells,
            f"hydra.sweep.dir={quote_override(relative(sweep_dir(work, label, seed)))}"),
            (trained,) if trained else ()))
    first = args.seeds[0]
    for label, seed in (("sr2l", first), ("pfm", None)):
        chosen, trained = policies[label, seed]
        steps.append(Step(f"generalisation_{label}", cep(
            "cep.evaluate", "-m", "sweep=generalisation", *chosen, *on_test_bank,
            f"arena={','.join(args.arenas)}",
            f"hydra.sweep.dir={quote_override(relative(work / 'generalisation' / label))}"),
            (trained,) if trained else ()))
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
            "command": "python scripts/reproduce.py " + " ".join(shlex.quote(str(portable(a, ROOT))) for a in argv),
            "started": started, "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "machine": machine(),
            "versions": versions,
            "banks": {"test": {"first_seed": named_bank("test"), "episodes_per_cell": args.episodes},
                      "training": "seed s plays reset(seed=(s + 1) * 2^24 + k) (cep.runs.banks)"},
            "seeds": {"seeds": args.seeds, "actor_seeds": args.actor_seeds}, "launcher": args.launcher,
            "jobs": args.jobs, "work": str(relative(work)), "wall_s": timing}


def reused_rows(args, table1: Path) -> list[dict]:
    """The Table 1 rows of the reused policies (``--reuse``), from the report's earlier ``table1.csv``; SystemExit
    when one of them is not there in every cell."""
    if not args.reuse:
        return []
    earlier = read_table1(table1) if table1.is_file() else []
    rows = [r for r in earlier if (r["agent"], r["seed"]) in args.reuse]
    cells = len(args.pursuers) * len(args.ratios)
    for policy, seed in sorted(args.reuse):
        if sum(r["agent"] == policy and r["seed"] == seed and r["escape_pct"] is not None for r in rows) < cells:
            sys.exit(f"reproduce: --reuse {policy}:{seed}: {relative(table1)} lacks its {cells} cells")
    return rows


def reused_steps(args, provenance_file: Path) -> dict:
    """The earlier reproduction's records of the steps behind the reused policies, marked as reused."""
    earlier = json.loads(provenance_file.read_text()).get("steps", {}) if provenance_file.is_file() else {}
    names = {f"{kind}_{name}_seed{seed}" for policy, seed in args.reuse
             for kind, name in (("train", EVALUATED[policy][0]), ("table1", policy))}
    return {name: {**record, "reused": True} for name, record in earlier.items() if name in names}


def in_order(rows: list[dict]) -> list[dict]:
    """Rows by policy (the headline's order), then training seed; each policy's cells keep their order."""
    order = list(SHORT)
    return sorted(rows, key=lambda r: (order.index(r["agent"]), -1 if r["seed"] is None else r["seed"]))


#: the committed models (``<out>/models/``): the headline's policies of the first seed, each replayed by
#: tests/test_models.py on the default cell's test-bank episodes it played for Table 1
COMMITTED = ("sr2l", "sr2l_actor", "actor_alone", "iac_1000", "iac")


def commit_models(args, runs: dict, sweeps: dict, out: Path) -> dict:
    """Copies each committed policy's run (``config.yaml``, ``model.zip``) and its default-cell episodes into
    ``<out>/models/`` and writes ``models.json``: policy -> its folder, mode, cell, episodes and escape %."""
    first, record = args.seeds[0], {}
    for policy in COMMITTED:
        if (policy, first) not in sweeps or DEFAULT_CELL not in sweeps[policy, first]:
            continue
        training, arguments = EVALUATED[policy]
        folder = out / "models" / f"{training}_seed{first}"
        folder.mkdir(parents=True, exist_ok=True)
        for name in ("config.yaml", "model.zip", "episodes.csv"):  # episodes.csv: the training's own record
            copy_file(runs[training, first] / name, folder / name)
        cell = sweeps[policy, first][DEFAULT_CELL]
        copy_file(Path(cell["dir"]) / "episodes.csv", out / "models" / f"{policy}_seed{first}_default_cell.csv")
        record[policy] = {"model": folder.name, "mode": "actor" if "eval.policy=actor" in arguments else "deployed",
                          "seed": first, "cell": dict(zip(("speed_ratio", "sensing_ratio", "pursuers"), DEFAULT_CELL)),
                          "bank": "test", "first_seed": named_bank("test"), "episodes": cell["metrics"]["episodes"],
                          "env": cell["env"],
                          "episodes_file": f"{policy}_seed{first}_default_cell.csv",
                          "escape_pct": round(100 * cell["metrics"]["escape_rate"], 1)}
    write_json(record, out / "models" / "models.json")
    return record


def write_report(args, runs: dict, policies: dict, work: Path, out: Path, kept: list[dict], reused: dict) -> None:
    sweeps = {key: collect_cells(sweep_dir(work, *key)) for key in policies}
    rows = [row for (label, seed), cells in sweeps.items() for row in table1_rows({label: cells}, seed)]
    add_paired(rows, "pfm")
    pairs = [pair for agent in AGAINST_SR2L for pair in paired_by_seed(rows, agent, "sr2l")]
    rows = in_order(rows + kept)
    write_table1(rows, out, POLICIES)
    commit_models(args, runs, sweeps, out)
    write_rows(pairs, out / "against_sr2l.csv")
    heads = headline(rows, DEFAULT_CELL, SHORT)
    for head in heads:
        mine = [p for p in pairs if p["agent"] == head["policy"]]
        if mine:
            head["versus_sr2l"] = verdict_counts(mine)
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
              "iac": [runs["iac_1000", s] for s in args.seeds if ("iac_1000", s) in runs]}
    convergence_summary(out, {a: r for a, r in curves.items() if r}, level=args.level)
    (out / "commands.md").write_text(commands_page(args, work, out, reused))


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
    parser.add_argument("--reuse", action="append", default=[], type=policy_seed, metavar="POLICY:SEED",
                        help="keep this policy's rows of the report's earlier table1.csv instead of training and "
                             "evaluating it again (repeat for more; e.g. actor_alone:3)")
    parser.add_argument("--jobs", type=int, default=2, help="steps at a time")
    parser.add_argument("--launcher", default="basic", choices=["basic", "joblib", "local_cluster", "slurm"],
                        help="the Hydra launcher of every step (slurm and local_cluster: submitit)")
    parser.add_argument("--launcher-arg", action="append", default=[], metavar="KEY=VALUE",
                        help="a launcher override, e.g. hydra.launcher.partition=gpu (repeat for more)")
    parser.add_argument("--report-only", action="store_true",
                        help="write the report from the work folder's finished steps without running any (the wall "
                             "times kept from the report's earlier PROVENANCE.json)")
    parser.add_argument("train_overrides", nargs="*", help="cep.train overrides of every training")
    return parser


def policy_seed(text: str) -> tuple[str, int]:
    """``--reuse``'s POLICY:SEED."""
    policy, _, seed = text.partition(":")
    if policy not in EVALUATED or not seed.isdigit():
        raise argparse.ArgumentTypeError(f"{text!r}: POLICY:SEED with POLICY one of {', '.join(EVALUATED)}")
    return policy, int(seed)


def main(argv=None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = argument_parser().parse_args(argv)
    if args.actor_seeds is None:
        args.actor_seeds = list(dict.fromkeys([*args.seeds, *range(max(args.seeds) + 1, max(args.seeds) + 3)]))
    missing = [s for s in args.seeds if s not in args.actor_seeds]
    if missing:
        sys.exit(f"reproduce: --seeds {missing} must be among --actor-seeds (SR2L deployed and its actor share runs)")
    work, out = args.work.resolve(), args.out.resolve()
    args.reuse = set(args.reuse)
    kept, kept_steps = reused_rows(args, out / "table1.csv"), reused_steps(args, out / "PROVENANCE.json")
    out.mkdir(parents=True, exist_ok=True)
    work.mkdir(parents=True, exist_ok=True)
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    runs = training_runs(args, work)
    policies = evaluated_policies(args, runs)
    start = time.perf_counter()
    steps = reproduction_steps(args, runs, policies, work, out)
    log = StepLog(work)
    if args.report_only:
        earlier = out / "PROVENANCE.json"
        timing = json.loads(earlier.read_text()).get("wall_s", {}) if earlier.is_file() else {}
    else:
        timing = {f"{name}_s": wall for name, wall in run_steps(
            steps, args.jobs, log.runner(steps, finished_steps(args, runs, policies, work))).items()}
    write_report(args, runs, policies, work, out, kept, kept_steps)
    if not args.report_only:
        timing["reproduction_s"] = round(time.perf_counter() - start, 1)
    (out / "PROVENANCE.json").write_text(json.dumps(provenance(args, argv, started, timing, work,
                                                               {**kept_steps, **log.steps}),
                                                    indent=2) + "\n")
    print((out / "headline.md").read_text())


if __name__ == "__main__":
    main()
