"""Benchmark SR2L's scaffold against the env step it rides on, and IAC vs SR2L training throughput; prints JSON.

    python scripts/benchmarks/scaffold.py [--steps 20000] [--train-steps 3000]
    python scripts/benchmarks/scaffold.py --baseline <another checkout> --out results/speed/scaffold.json

1. Side by side in one loop, on the same states: the env step (the DummyVecEnv + Monitor step that
   SAC's collection makes) and SR2L's scaffold (``SR2L.choose``: the planner's action and the
   comparator's estimates of Algorithm 1).
2. Training env-steps per second of IAC and SR2L with the default settings (one gradient step per env
   step, [256, 256] nets, the channels, SR2L's imitation step, 1 torch thread), run one after the other.
3. With ``--baseline``: the scaffold's cost of this checkout against another's (e.g. a worktree of an earlier
   commit, with its own ``.venv`` if it has one), the two measured in alternating processes (ABBA) on the same states,
   ``--rounds`` of each; the ratio: the median over rounds of this / baseline within the round (also given: the ratios
   of the medians and of the minima); the target: this checkout's scaffold within 10% of the baseline's. The env
   step of the same loops is compared the same way (``env_step_this_over_baseline``).
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from bench_output import emit

from cep.runs.config import TrainRun
from cep.runs.train import build_model, make_vec_env


def training_envs(cfg: TrainRun):
    """``make_vec_env`` of this checkout, or of an earlier one (``--baseline``) whose version took the seed too."""
    if "seed" in inspect.signature(make_vec_env).parameters:
        return make_vec_env(cfg, cfg.env_kwargs(), cfg.seed)
    return make_vec_env(cfg, cfg.env_kwargs())


def scaffold_vs_step(steps: int, seed: int) -> dict:
    cfg = TrainRun(seed=seed)
    model = build_model(cfg, training_envs(cfg))
    rng = np.random.default_rng(seed)
    model.env.reset()
    t_step = t_scaffold = 0.0
    takeovers = 0
    for _ in range(steps):
        actor = rng.uniform(-1, 1, size=(1, 2)).astype(np.float32)
        t0 = time.perf_counter()
        choice = model.choose(actor)
        t1 = time.perf_counter()
        model.env.step(choice.executed)
        t2 = time.perf_counter()
        t_scaffold += t1 - t0
        t_step += t2 - t1
        takeovers += int(choice.takeover.sum())
    return {"steps": steps, "env_step_us": round(1e6 * t_step / steps, 2),
            "scaffold_us": round(1e6 * t_scaffold / steps, 2),
            "scaffold_over_env_step": round(t_scaffold / t_step, 3), "takeover_rate": round(takeovers / steps, 3)}


def training_throughput(agent: str, steps: int, seed: int) -> dict:
    cfg = TrainRun(seed=seed)
    cfg.agent.name = agent
    cfg.agent.sac.learning_starts, cfg.agent.sac.buffer_size = 200, steps + 10
    model = build_model(cfg, training_envs(cfg))
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    elapsed = time.perf_counter() - start
    return {"agent": agent, "env_steps": steps, "wall_s": round(elapsed, 2), "steps_per_s": round(steps / elapsed, 1)}


def scaffold_in(checkout: Path, steps: int, seed: int) -> dict:
    """``scaffold_vs_step`` run by ``checkout``'s own code (and its ``.venv``'s Python where it has one)."""
    python = checkout / ".venv" / "bin" / "python"
    out = subprocess.run([str(python if python.is_file() else sys.executable), __file__, "--scaffold-only",
                          "--steps", str(steps), "--seed", str(seed)], cwd=checkout, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(checkout)}, check=True)
    return json.loads(out.stdout)


def against_baseline(baseline: Path, steps: int, rounds: int, seed: int) -> dict:
    from cep.runs.records import code_version  # here, like machine(): a baseline's scaffold-only run may predate them

    here = Path(__file__).resolve().parents[2]
    found: dict[str, list[dict]] = {"this": [], "baseline": []}
    for round_ in range(rounds):  # which goes first alternates: a drift of the machine's speed favours neither
        order = ("this", "baseline") if round_ % 2 == 0 else ("baseline", "this")
        for which in order:
            found[which].append(scaffold_in(here if which == "this" else baseline.resolve(), steps, seed))
    median = {k: statistics.median(r["scaffold_us"] for r in v) for k, v in found.items()}
    fastest = {k: min(r["scaffold_us"] for r in v) for k, v in found.items()}
    # paired by round (the two processes of a round run back to back, on the machine as it is then): the shared
    # machine's speed drifts 1.5x between rounds, more than the difference measured
    paired = statistics.median(a["scaffold_us"] / b["scaffold_us"] for a, b in zip(found["this"], found["baseline"]))
    return {"baseline": code_version(baseline), "rounds": rounds, "steps_per_round": steps,
            "scaffold_us_median": median, "scaffold_us_min": fastest,
            "this_over_baseline": round(paired, 3), "statistic": "median over rounds of this / baseline in the round",
            "this_over_baseline_of_medians": round(median["this"] / median["baseline"], 3),
            "this_over_baseline_of_minima": round(fastest["this"] / fastest["baseline"], 3),
            "target": "<= 1.1", "met": paired <= 1.1,
            "same_takeovers": found["this"][0]["takeover_rate"] == found["baseline"][0]["takeover_rate"],
            # the env step the scaffold rides on (SAC's DummyVecEnv + Monitor step), timed in the same loops
            "env_step_this_over_baseline": round(statistics.median(
                a["env_step_us"] / b["env_step_us"] for a, b in zip(found["this"], found["baseline"])), 3),
            "rounds_measured": found}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--train-steps", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--baseline", type=Path, help="another checkout whose scaffold this one's is timed against")
    parser.add_argument("--rounds", type=int, default=5, help="alternating processes of each, with --baseline")
    parser.add_argument("--scaffold-only", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--out", type=Path, help="also write the JSON here")
    args = parser.parse_args()
    torch.set_num_threads(1)
    scaffold_vs_step(500, args.seed)  # warm-up: numba compilation, caches
    if args.scaffold_only:
        print(json.dumps(scaffold_vs_step(args.steps, args.seed)))
        return
    from cep.runs.scheduler import machine  # here: a --baseline checkout's scaffold-only run may predate it (7296b0b)

    report = {"machine": machine(),
              "scaffold": scaffold_vs_step(args.steps, args.seed),
              "training": [training_throughput(a, args.train_steps, args.seed) for a in ("iac", "sr2l")]}
    iac, sr2l = (r["steps_per_s"] for r in report["training"])
    report["training_sr2l_over_iac_time"] = round(iac / sr2l, 3)
    if args.baseline:
        report["against_baseline"] = against_baseline(args.baseline, args.steps // 4, args.rounds, args.seed)
    emit(report, args.out)


if __name__ == "__main__":
    main()
