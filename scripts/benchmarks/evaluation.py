"""Benchmark evaluation: microseconds per env step of the episode runner for each policy; prints JSON.

    python scripts/benchmarks/evaluation.py                                   # PFM in the default cell
    python scripts/benchmarks/evaluation.py --model outputs/reproduce/sr2l_seed0 --pursuers 30 50

The cost of a Table 1 sweep per step played: ``cep.runs.episodes.run_episodes`` as ``cep.evaluate`` calls it
(64 envs in lockstep, one policy call per step, through ``gymnasium.make``) on the first ``--episodes`` seeds of
the evaluation bank, for the planner and, given an SR2L run, its actor alone and its deployed policy (actor +
scaffold). Warm: each (policy, cell) first plays 10 untimed episodes (numba compiles on a fresh install's first
call). CPU time of this process (``time.process_time``), the best of ``--repeats`` and the median, with torch on
one thread as in the sweeps. This script reports, it does not judge. The machine is shared and its speed drifts
within minutes (two checkouts timed in turn here differed by more than a code change): to compare code, time both
ways interleaved in one process instead (``outputs/report/research/probes/ab_step_parts.py``).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from dataclasses import replace

import torch

from cep.agents.planner import PotentialField
from cep.agents.policies import PlannerPolicy, load_policy, model_path
from cep.runs.config import EvaluateRun, check_environment, load_run_config
from cep.runs.episodes import run_episodes, seed_bank


def cost_per_step(env_kwargs: dict, policy, episodes: int, repeats: int, first_seed: int) -> dict:
    run_episodes(env_kwargs, policy, seed_bank(first_seed, 10))  # warm: compiled kernels, torch's first calls
    costs, steps = [], 0
    for _ in range(repeats):
        start = time.process_time()
        played = run_episodes(env_kwargs, policy, seed_bank(first_seed, episodes))
        steps = sum(e.steps for e in played)
        costs.append(1e6 * (time.process_time() - start) / steps)
    return {"us_per_step_best": round(min(costs), 1), "us_per_step_median": round(statistics.median(costs), 1),
            "steps": steps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", help="an SR2L run folder: also time its actor alone and its deployed policy")
    parser.add_argument("--pursuers", type=int, nargs="+", default=[30])
    parser.add_argument("--episodes", type=int, default=128, help="episodes per repeat (the seed bank's first)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    torch.set_num_threads(1)
    base = EvaluateRun()
    policies = {"pfm": (PlannerPolicy(PotentialField()), base.env)}
    if args.model:
        zip_path, run_env = model_path(args.model), load_run_config(args.model).env
        for kind in ("actor", "deployed"):
            policies[kind] = (load_policy(zip_path, kind, "cpu"), run_env)
    results = {}
    for pursuers in args.pursuers:
        for name, (policy, env) in policies.items():
            env_kwargs = check_environment(replace(base, pursuers=pursuers, env=env))
            results[f"{name}_{pursuers}_pursuers"] = cost_per_step(env_kwargs, policy, args.episodes, args.repeats,
                                                                   base.eval.first_seed)
    print(json.dumps({"machine": platform.node(), "python": platform.python_version(), "model": args.model,
                      "episodes": args.episodes, "repeats": args.repeats, "results": results}, indent=2))


if __name__ == "__main__":
    main()
