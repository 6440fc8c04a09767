"""Benchmark the simulator: env steps per second and the one-step reward estimator's cost; prints JSON.

    python scripts/bench_env.py            # the full grid (about a minute)
    python scripts/bench_env.py --steps 2000 --pursuers 30 --rays 72

Random actions and the potential-field planner, for each pursuer count and LIDAR resolution, in
one process, resets included (through ``gymnasium.make``, i.e. with its wrappers). The targets of
issue 2 are >= 20,000 steps/s at rect200 / 30 pursuers / 72 rays and <= 1.5x cost from 10 to 50
pursuers; this script reports, it does not judge.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import gymnasium as gym
import numpy as np

import cep
from cep.agents.planner import PotentialField
from cep.sim.reward import predict_reward


def steps_per_second(env: gym.Env, policy: str, steps: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, 2)).astype(np.float32)
    planner = PotentialField()
    inner = env.unwrapped
    env.reset(seed=seed)
    episodes, rays = 0, 0
    start = time.perf_counter()
    for k in range(steps):
        action = actions[k] if policy == "random" else planner.action(inner.sensed)
        _, _, terminated, truncated, _ = env.step(action)
        rays += inner.rays_cast
        if terminated or truncated:
            episodes += 1
            env.reset()
    elapsed = time.perf_counter() - start
    return {"steps_per_s": round(steps / elapsed, 1), "us_per_step": round(1e6 * elapsed / steps, 2),
            "episodes": episodes, "rays_cast_per_step": round(rays / steps, 2)}


def estimator_cost(calls: int, seed: int) -> dict:
    """Cost of one ``predict_reward`` call, on situations with pursuers sensed (the costly case)."""
    env = gym.make(cep.ENV_ID)
    inner = env.unwrapped
    planner = PotentialField()
    situations = []
    env.reset(seed=seed)
    while len(situations) < 200:  # collect sensed situations along planner episodes
        _, _, term, trunc, _ = env.step(planner.action(inner.sensed))
        if len(inner.sensed.pursuer_positions):
            situations.append(inner.sensed)
        if term or trunc:
            env.reset()
    actions = np.random.default_rng(seed).uniform(-1, 1, size=(calls, 2))
    start = time.perf_counter()
    for k in range(calls):
        predict_reward(situations[k % len(situations)], actions[k], inner.boundary, inner.reward_params)
    elapsed = time.perf_counter() - start
    return {"us_per_call": round(1e6 * elapsed / calls, 2), "calls": calls,
            "mean_sensed_pursuers": round(float(np.mean([len(s.pursuer_positions) for s in situations])), 2)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000, help="env steps per measurement")
    parser.add_argument("--pursuers", type=int, nargs="+", default=[10, 30, 50])
    parser.add_argument("--rays", type=int, nargs="+", default=[72, 360])
    parser.add_argument("--arena", default="rect200")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    results = []
    for n_rays in args.rays:
        for m in args.pursuers:
            env = gym.make(cep.ENV_ID, arena=args.arena, n_pursuers=m, n_rays=n_rays)
            steps_per_second(env, "random", min(args.steps, 500), args.seed)  # warm-up (numba compile, caches)
            for policy in ("random", "planner"):
                row = {"arena": args.arena, "pursuers": m, "n_rays": n_rays, "policy": policy}
                row.update(steps_per_second(env, policy, args.steps, args.seed))
                results.append(row)
    by_key = {(r["pursuers"], r["n_rays"], r["policy"]): r["us_per_step"] for r in results}
    scaling = {}
    if 10 in args.pursuers and 50 in args.pursuers:
        for n_rays in args.rays:
            for policy in ("random", "planner"):
                scaling[f"cost_50_over_10_pursuers[{policy},{n_rays} rays]"] = round(
                    by_key[(50, n_rays, policy)] / by_key[(10, n_rays, policy)], 3)
    report = {
        "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
        "env": results,
        "scaling": scaling,
        "estimator": estimator_cost(20000, args.seed),
    }
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
