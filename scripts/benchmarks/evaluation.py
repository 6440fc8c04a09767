"""Benchmark evaluation: a Table 1 sweep against the bare env playing the same episodes and actions; prints JSON.

    python scripts/benchmarks/evaluation.py                                      # PFM, the whole sweep
    python scripts/benchmarks/evaluation.py --model outputs/reproduce/runs/sr2l_seed0 --policy actor
    python scripts/benchmarks/evaluation.py --episodes 200 --pursuers 30 50      # a quicker look

1. The sweep as a user runs it, timed from outside: ``python -m cep.evaluate -m sweep=table1 ...`` (Hydra's basic
   launcher: every cell in one process) into a fresh folder, process start and every cell's files included.
2. The same episodes played again in this process, each action recorded (untimed).
3. The bare env (``ConfinementEscapeEnv``, no wrappers) replaying the recorded actions from the same seeds, timed:
   the physics, sensing and reward of exactly those episodes and nothing else.

The ratio sweep / bare is what the evaluation machinery costs on top of the simulator (issue 27's targets: <= 1.5
for the planner, <= 2 for an actor alone). Warm: numba's kernels compile on a fresh install's first call, so one
short sweep runs first. The machine is shared: compare ratios taken in one run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from bench_output import emit

from cep.runs.scheduler import machine

from cep.analysis.report import cell_of, collect_results
from cep.runs.config import EvaluateRun
from cep.runs.start_up import check_environment
from cep.runs.groups import build_planner, group_option
from cep.runs.run_files import load_run_config
from cep.runs.episodes import run_episodes, seed_bank
from cep.sim.env import ConfinementEscapeEnv

ROOT = Path(__file__).resolve().parents[2]
TARGETS = {"planner": 1.5, "actor": 2.0, "deployed": None}


class Recorder:
    """A policy that plays ``policy`` and keeps, per env slot and episode, every action it took."""

    def __init__(self, policy):
        self.policy, self.label = policy, policy.label
        self.batch = getattr(policy, "batch", None)
        self.model = getattr(policy, "model", None)
        self.actions: dict[int, list] = {}

    def act(self, obs, envs):
        actions, acted = self.policy.act(obs, envs)
        for env, action in zip(envs, actions):
            self.actions.setdefault(id(env), []).append(np.array(action, dtype=np.float32))
        return actions, acted


def recorded_actions(env_kwargs: dict, policy, seeds) -> dict[int, list]:
    """seed -> the actions ``policy`` takes in that episode (played one episode at a time, so they can be told
    apart)."""
    out = {}
    for seed in seeds:
        recorder = Recorder(policy)
        run_episodes(env_kwargs, recorder, [seed], batch=1)
        out[seed] = next(iter(recorder.actions.values()))
    return out


def replay_seconds(env_kwargs: dict, actions: dict[int, list]) -> tuple[float, int]:
    """The bare env's time to play every recorded episode again from its seed, and the steps played."""
    env = ConfinementEscapeEnv(**env_kwargs)
    steps, start = 0, time.perf_counter()
    for seed, sequence in actions.items():
        env.reset(seed=seed)
        for action in sequence:
            env.step(action)
        steps += len(sequence)
    return time.perf_counter() - start, steps


def sweep_command(args, out: Path, episodes: int, pursuers, ratios) -> list[str]:
    chosen = ["agent=planner", f"planner={args.planner}"] if args.model is None else [
        f"agent={'sr2l' if args.policy != 'iac' else 'iac'}", f"model={args.model}",
        *([f"eval.policy={args.policy}"] if args.policy != "iac" else [])]
    return [sys.executable, "-m", "cep.evaluate", "-m", "sweep=table1", *chosen, "hydra/launcher=basic",
            f"eval.episodes={episodes}", f"pursuers={','.join(map(str, pursuers))}", f"ratios={','.join(ratios)}",
            f"hydra.sweep.dir={out}"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", help="a trained run folder: its --policy instead of the planner")
    parser.add_argument("--policy", choices=["actor", "deployed", "iac"], default="actor")
    parser.add_argument("--planner", default="pfm", help="the planner swept without --model (conf/planner/)")
    parser.add_argument("--episodes", type=int, default=1000, help="episodes a cell")
    parser.add_argument("--pursuers", type=int, nargs="+", default=[10, 20, 30, 40, 50])
    parser.add_argument("--ratios", nargs="+", default=["v1_r1", "v1_r2", "v15_r15", "v2_r1", "v2_r2"])
    parser.add_argument("--out", type=Path, help="also write the JSON here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    work = Path(tempfile.mkdtemp(prefix="bench_eval_"))
    try:
        subprocess.run(sweep_command(args, work / "warm", 2, [30], ["v15_r15"]), cwd=ROOT, check=True,
                       capture_output=True)
        start = time.perf_counter()
        subprocess.run(sweep_command(args, work / "sweep", args.episodes, args.pursuers, args.ratios), cwd=ROOT,
                       check=True, capture_output=True, env={**os.environ, "HYDRA_FULL_ERROR": "1"})
        sweep_s = time.perf_counter() - start
        base = EvaluateRun()
        if args.model is None:
            from cep.agents.policies import PlannerPolicy

            policy, run_env = PlannerPolicy(build_planner(group_option("planner", args.planner))), base.env
        else:
            from cep.agents.policies import load_policy

            policy = load_policy(args.model, "actor" if args.policy == "iac" else args.policy)
            run_env = load_run_config(args.model).env
        bare_s, steps, cells = 0.0, 0, {}
        for result in collect_results(work / "sweep"):
            v, r, m = cell_of(result)
            env_kwargs = check_environment(replace(base, pursuers=m, speed_ratio=v, sensing_ratio=r, env=run_env))
            actions = recorded_actions(env_kwargs, policy, seed_bank(base.eval.first_seed, args.episodes))
            seconds, played = replay_seconds(env_kwargs, actions)
            bare_s, steps = bare_s + seconds, steps + played
            cells[f"V{v:g}_R{r:g}_m{m}"] = {"sweep_cell_s": result["wall_s"], "bare_s": round(seconds, 2),
                                            "steps": played}
    finally:
        shutil.rmtree(work, ignore_errors=True)
    kind = "planner" if args.model is None else args.policy
    ratio = sweep_s / bare_s
    target = TARGETS.get(kind)
    emit({"machine": machine(),
          "policy": kind if args.model is None else f"{args.model} ({args.policy})",
          "cells": len(cells), "episodes_per_cell": args.episodes, "steps": steps,
          "sweep_s": round(sweep_s, 1), "bare_env_s": round(bare_s, 1),
          "bare_env_steps_per_s": round(steps / bare_s), "sweep_over_bare": round(ratio, 3),
          "target": target, "met": None if target is None else ratio <= target,
          "per_cell": cells}, args.out)


if __name__ == "__main__":
    main()
