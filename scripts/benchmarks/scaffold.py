"""Benchmark SR2L's scaffold against the env step it rides on, and IAC vs SR2L training throughput; prints JSON.

    python scripts/benchmarks/scaffold.py [--steps 20000] [--train-steps 3000]

1. Side by side in one loop, on the same states: the env step (the DummyVecEnv + Monitor step that
   SAC's collection makes) and SR2L's scaffold (``SR2L.choose``: the planner's action and the two
   one-step reward estimates of Algorithm 1). Issue 3's target: the scaffold adds <= 15% to an env step.
2. Training env-steps per second of IAC and SR2L with the default settings (one gradient step per env
   step, [256, 256] nets, the channels, SR2L's imitation step, 1 torch thread), run one after the other.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from cep.runs.config import TrainRun
from cep.runs.train import build_model, make_vec_env


def scaffold_vs_step(steps: int, seed: int) -> dict:
    cfg = TrainRun(seed=seed)
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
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
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()))
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    elapsed = time.perf_counter() - start
    return {"agent": agent, "env_steps": steps, "wall_s": round(elapsed, 2), "steps_per_s": round(steps / elapsed, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--train-steps", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    scaffold_vs_step(500, args.seed)  # warm-up: numba compilation, caches
    report = {"scaffold": scaffold_vs_step(args.steps, args.seed),
              "training": [training_throughput(a, args.train_steps, args.seed) for a in ("iac", "sr2l")]}
    iac, sr2l = (r["steps_per_s"] for r in report["training"])
    report["training_sr2l_over_iac_time"] = round(iac / sr2l, 3)
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
