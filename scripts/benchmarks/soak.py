"""Soak the simulator: many planner episodes in one process, and the resident memory along the way; prints JSON.

    python scripts/benchmarks/soak.py                # 100,000 episodes, rect200, 30 pursuers (~10 min on 2 cores)
    python scripts/benchmarks/soak.py --episodes 5000 --every 500

Issue 9's target: after 100,000 episodes the RSS is within 10 MB of its value after the first 2,000.
The process's resident set size is read from /proc/self/statm (Linux); Python's own object count is
reported beside it, so a growth outside Python objects (pymunk, numba, buffers) shows as such.
This script reports, it does not judge.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import time

import gymnasium as gym

import cep
from cep.agents.planner import PotentialField


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100_000)
    parser.add_argument("--every", type=int, default=5_000, help="episodes between two RSS readings")
    parser.add_argument("--reference", type=int, default=2_000, help="the episode whose RSS the end is compared to")
    parser.add_argument("--pursuers", type=int, default=30)
    parser.add_argument("--arena", default="rect200")
    args = parser.parse_args(argv)
    env = gym.make(cep.ENV_ID, arena=args.arena, n_pursuers=args.pursuers)
    inner, planner = env.unwrapped, PotentialField()
    curve, steps, start = [{"episode": 0, "rss_mb": round(rss_mb(), 1), "objects": len(gc.get_objects())}], 0, \
        time.perf_counter()
    for episode in range(1, args.episodes + 1):
        env.reset(seed=episode)
        while True:
            _, _, terminated, truncated, _ = env.step(planner.action(inner.sensed))
            steps += 1
            if terminated or truncated:
                break
        if episode % args.every == 0 or episode in (args.reference, args.episodes):
            curve.append({"episode": episode, "rss_mb": round(rss_mb(), 1), "objects": len(gc.get_objects()),
                          "wall_s": round(time.perf_counter() - start, 1)})
    reference = next((c["rss_mb"] for c in curve if c["episode"] == args.reference), curve[1]["rss_mb"])
    print(json.dumps({"machine": {"python": platform.python_version(), "processor": platform.machine()},
                      "arena": args.arena, "pursuers": args.pursuers, "episodes": args.episodes, "steps": steps,
                      "rss_curve": curve, "rss_at_reference_mb": reference,
                      "growth_after_reference_mb": round(curve[-1]["rss_mb"] - reference, 1)}, indent=2))


if __name__ == "__main__":
    main()
