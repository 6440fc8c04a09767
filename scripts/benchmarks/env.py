"""Benchmark the simulator: env steps per second, where a step's time goes, resets, the estimator; prints JSON.

    python scripts/benchmarks/env.py --out results/speed/env.json    # the full grid (a few minutes)
    python scripts/benchmarks/env.py --steps 5000 --pursuers 10 30 50 --rays 72

Everything is warm: the numba kernels compile on the first call of a fresh install (seconds, then cached on
disk), so each configuration first runs 1,000 untimed steps. Random actions and the potential-field planner,
for each pursuer count and LIDAR resolution, in one process, resets included, through ``gymnasium.make``
(its wrappers included) and on the bare env. posggym's pymunk pursuit-evasion env is timed beside it where posggym
is installed. ``targets`` sets each figure beside its target, measured in this one run (the machine's speed
varies from day to day, so only ratios of one run compare; the load average is recorded with them). The grid and the
resets are timed ``--repeats`` times over, each figure the median of its repeats:

- the cost of a step from 10 to 50 pursuers <= 1.5x, with random actions and with the planner (72 rays);
- a reset <= 2 steps' cost at 30 pursuers, with a seed and without;
- >= 20,000 steps/s at 30 pursuers, 72 rays, random actions, through gymnasium.make (on a quiet core).

``scaling_floor`` is the first ratio if nothing but pymunk's parts of the step grew from 10 to 50 pursuers (its
space step with the velocities' batch write, and the LIDAR's segment queries, from ``breakdown``) on top of the bare
env's step at 10: what the simulator's specification (pymunk bodies, pymunk queries) costs by itself.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from pathlib import Path

import gymnasium as gym
import numpy as np

from bench_output import emit

from cep.runs.scheduler import machine

import cep
from cep.agents.planner import PotentialField
from cep.sim import env as env_module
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


def breakdown(n_pursuers: int, steps: int, seed: int) -> dict:
    """Microseconds per step spent in each part of the bare env's step, random actions (timers add ~0.1 us a part)."""
    totals: dict[str, float] = defaultdict(float)

    def timed(name, fn):
        def wrapper(*args, **kwargs):
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            totals[name] += time.perf_counter() - t0
            return out
        return wrapper

    env = env_module.ConfinementEscapeEnv(n_pursuers=n_pursuers)
    world_cls = env.world.__class__
    patches = {(env_module, "_commands"): "compiled: commands (Eqs. 1-4)",
               (env_module, "_sense"): "compiled: sense (distances, d_b, boundary rays, culling)",
               (env_module, "_step_outcome"): "compiled: outcome (capture, escape, Eq. reward)",
               (env_module, "observation"): "compiled: observation (Eq. state)",
               (env_module, "cast_rays"): "pymunk: LIDAR segment queries",
               (world_cls, "step"): "pymunk: batch set + space steps",
               (world_cls, "state"): "pymunk: batch get"}
    originals = {key: getattr(*key) for key in patches}
    try:
        for (owner, name), label in patches.items():
            setattr(owner, name, timed(label, originals[(owner, name)]))
        rng = np.random.default_rng(seed)
        env.reset(seed=seed)
        for _ in range(500):  # warm the wrappers too
            if env.step(rng.uniform(-1, 1, 2))[2] or env.t >= env.t_max:
                env.reset()
        totals.clear()
        start = time.perf_counter()
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 2))
            if terminated or truncated:
                env.reset()
        elapsed = time.perf_counter() - start
    finally:
        for key, fn in originals.items():
            setattr(*key, fn)
    parts = {k: round(1e6 * v / steps, 2) for k, v in totals.items()}
    parts["python glue, resets and the rest"] = round(1e6 * elapsed / steps - sum(parts.values()), 2)
    return {"pursuers": n_pursuers, "us_per_step": round(1e6 * elapsed / steps, 2), "parts_us": parts}


def reset_cost(n_pursuers: int, resets: int) -> dict:
    env = env_module.ConfinementEscapeEnv(n_pursuers=n_pursuers)
    for s in range(100):
        env.reset(seed=s)
    out = {}
    for label, seeds in (("with_seed", range(resets)), ("without_seed", [None] * resets)):
        start = time.perf_counter()
        for s in seeds:
            env.reset(seed=s)
        out[f"us_{label}"] = round(1e6 * (time.perf_counter() - start) / resets, 1)
    return {"pursuers": n_pursuers, **out}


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


def posggym_figure(steps: int, seed: int) -> dict:
    """posggym's pymunk pursuit-evasion env with random actions, where posggym is installed."""
    try:
        import posggym
    except ImportError:
        return {"installed": False}
    env = posggym.make("PursuitEvasionContinuous-v0")
    env.reset(seed=seed)
    for _ in range(200):
        env.step({i: env.action_spaces[i].sample() for i in env.agents})
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, done, _ = env.step({i: env.action_spaces[i].sample() for i in env.agents})
        if done or all(terminated.values()) or all(truncated.values()):
            env.reset()
    return {"installed": True, "steps_per_s": round(steps / (time.perf_counter() - start), 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000, help="env steps per measurement")
    parser.add_argument("--pursuers", type=int, nargs="+", default=[10, 30, 50])
    parser.add_argument("--rays", type=int, nargs="+", default=[72, 360])
    parser.add_argument("--arena", default="rect200")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=5, help="the grid and the resets timed this many times over")
    parser.add_argument("--out", type=Path, help="also write the JSON here")
    args = parser.parse_args()

    compile_start = time.perf_counter()
    warm = gym.make(cep.ENV_ID)
    warm.reset(seed=0)
    warm.step(warm.action_space.sample())  # the first call compiles or loads every kernel
    first_step_s = round(time.perf_counter() - compile_start, 2)
    envs = {}
    for n_rays in args.rays:
        for m in args.pursuers:
            for wrapped in (True, False):
                env = gym.make(cep.ENV_ID, arena=args.arena, n_pursuers=m, n_rays=n_rays) if wrapped else \
                    env_module.ConfinementEscapeEnv(arena=args.arena, n_pursuers=m, n_rays=n_rays)
                steps_per_second(env, "random", 1000, args.seed)  # warm-up
                envs[(m, n_rays, "gymnasium.make" if wrapped else "bare env")] = env
    # the whole grid and the resets --repeats times over; each figure the median of its repeats, each ratio the
    # median of the ratios within a repeat (its two sides measured seconds apart): the shared machine's speed
    # drifts within a run by more than the differences measured
    timings, reset_runs = defaultdict(list), []
    for _ in range(args.repeats):
        for (m, n_rays, through), env in envs.items():
            for policy in ("random", "planner"):
                timings[(m, n_rays, policy, through)].append(steps_per_second(env, policy, args.steps, args.seed))
        reset_runs.append({m: reset_cost(m, 2000) for m in args.pursuers})
    results = []
    for (m, n_rays, policy, through), runs in timings.items():
        us = statistics.median(r["us_per_step"] for r in runs)
        results.append({"arena": args.arena, "pursuers": m, "n_rays": n_rays, "policy": policy, "through": through,
                        "steps_per_s": round(1e6 / us, 1), "us_per_step": us,
                        "us_per_step_repeats": [r["us_per_step"] for r in runs], "episodes": runs[0]["episodes"],
                        "rays_cast_per_step": runs[0]["rays_cast_per_step"]})
    by_key = {(r["pursuers"], r["n_rays"], r["policy"], r["through"]): r["us_per_step"] for r in results}

    def per_repeat(numerator, denominator) -> float:
        return round(statistics.median(numerator(i) / denominator(i) for i in range(args.repeats)), 3)

    def step_us(key):
        return lambda i: timings[key][i]["us_per_step"]

    scaling = {}
    if 10 in args.pursuers and 50 in args.pursuers:
        for n_rays in args.rays:
            for policy in ("random", "planner"):
                scaling[f"cost_50_over_10_pursuers[{policy},{n_rays} rays]"] = per_repeat(
                    step_us((50, n_rays, policy, "gymnasium.make")), step_us((10, n_rays, policy, "gymnasium.make")))
    resets = [{"pursuers": m, **{key: statistics.median(run[m][key] for run in reset_runs)
                                 for key in ("us_with_seed", "us_without_seed")}} for m in args.pursuers]
    reset_in_steps = {}
    if 30 in args.pursuers:
        for label in ("with_seed", "without_seed"):
            reset_in_steps[label] = per_repeat(lambda i, label=label: reset_runs[i][30][f"us_{label}"],
                                               step_us((30, args.rays[0], "random", "bare env")))
    report = {
        "machine": machine(),
        "first_step_s (compile or load the kernels)": first_step_s,
        "env": results,
        "scaling": scaling,
        "breakdown": [breakdown(m, min(args.steps, 10000), args.seed) for m in args.pursuers],
        "reset": resets,
        "reset_in_steps_30_pursuers": reset_in_steps,
        "estimator": estimator_cost(20000, args.seed),
        "posggym_pursuit_evasion": posggym_figure(min(args.steps, 5000), args.seed),
    }
    report["scaling_floor"] = scaling_floor(report["breakdown"], by_key)
    report["targets"] = targets(by_key, scaling, reset_in_steps, args.rays[0])
    emit(report, args.out)


PYMUNK_PARTS = ("pymunk: batch set + space steps", "pymunk: LIDAR segment queries")


def scaling_floor(breakdown_rows: list[dict], by_key: dict) -> dict | None:
    """The step's cost at 50 over 10 pursuers (random actions, 72 rays) if only pymunk's parts grew."""
    parts = {row["pursuers"]: row["parts_us"] for row in breakdown_rows}
    base = by_key.get((10, 72, "random", "bare env"))
    if 10 not in parts or 50 not in parts or base is None:
        return None
    grown = {name: round(parts[50][name] - parts[10][name], 2) for name in PYMUNK_PARTS}
    return {"cost_50_over_10_pursuers if only pymunk's parts grew [random, 72 rays]":
            round((base + sum(grown.values())) / base, 3),
            "bare step at 10 pursuers, us": base, "growth of pymunk's parts, us": grown}


def targets(by_key: dict, scaling: dict, reset_in_steps: dict, n_rays: int) -> dict:
    """Each target of the docstring: what this run measured, the target, and whether it is met."""
    out = {}

    def judge(name: str, measured: float | None, target: float, at_most: bool) -> None:
        if measured is not None:
            out[name] = {"measured": measured, "target": ("<= " if at_most else ">= ") + f"{target:g}",
                         "met": bool(measured <= target if at_most else measured >= target)}

    for policy in ("random", "planner"):
        judge(f"step cost, 50 over 10 pursuers ({policy})",
              scaling.get(f"cost_50_over_10_pursuers[{policy},{n_rays} rays]"), 1.5, True)
    for label, measured in reset_in_steps.items():
        judge(f"reset in steps, 30 pursuers ({label.replace('_', ' ')})", measured, 2.0, True)
    wrapped_us = by_key.get((30, n_rays, "random", "gymnasium.make"))
    judge("steps/s, 30 pursuers, random actions", wrapped_us and round(1e6 / wrapped_us), 20000, False)
    return out


if __name__ == "__main__":
    main()
