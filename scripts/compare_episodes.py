"""Do two checkouts play the same episodes? Digests of every position, velocity, observation and reward over a grid
of arenas, pursuer counts and speeds, policies (random actions, the potential field), seeded and unseeded resets and
reset options that place pursuers against a wall, in this checkout and in another; prints JSON.

    python scripts/compare_episodes.py --baseline <another checkout> --out results/checks/episodes.json

A wider net than tests/test_episode_digests.py, which pins the reproduction's cells: run it before calling a change
of the simulator bit for bit. Each checkout plays with its own code (and its ``.venv``'s Python where it has one);
an env is reused across its episodes, as evaluations and trainings reuse theirs.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ARENAS = ("rect200", "star", "l_shape", "hexagon", "circle")


def cases() -> list[dict]:
    grid = [{"env": {"arena": arena, "n_pursuers": m}, "policy": policy}
            for arena in ARENAS for m in (10, 30, 50) for policy in ("planner", "random")]
    return grid + [
        {"env": {"n_pursuers": 30, "pursuer_min_speed": 20.0, "pursuer_max_speed": 30.0,
                 "pursuer_sensing_radius_min": 3.0}, "policy": "random"},  # several physics substeps a step
        {"env": {"n_pursuers": 50, "evader_max_speed": 15.0, "pursuer_max_speed": 15.0}, "policy": "planner"},
        {"env": {"n_pursuers": 0}, "policy": "random"},
        {"env": {"n_pursuers": 8}, "policy": "random", "options": "against_walls"},
    ]


def against_walls(seed: int) -> dict:
    """Eight pursuers placed by a reset option on rect200's north and south walls, overlapping them."""
    rng = np.random.default_rng(seed)
    return {"pursuers": [{"position": [float(rng.uniform(-99.5, 99.5)), 99.2 if k % 2 else -99.6],
                          **({"heading": float(rng.uniform(0, 2 * np.pi))} if k % 3 else {})} for k in range(8)]}


def digest(case: dict, episodes: int) -> dict:
    """The case's episodes in this process's cep: their sha256 and their steps."""
    from cep.agents.planner import PotentialField
    from cep.sim.env import ConfinementEscapeEnv

    env, planner, rng = ConfinementEscapeEnv(**case["env"]), PotentialField(), np.random.default_rng(1)
    h, steps = hashlib.sha256(), 0
    for k in range(episodes):
        options = against_walls(k) if case.get("options") == "against_walls" else None
        obs, _ = env.reset(seed=None if k % 3 == 2 else k, options=options)  # every third reset unseeded
        done = False
        while not done:
            action = planner.action(env.sensed) if case["policy"] == "planner" else rng.uniform(-1, 1, 2)
            obs, reward, terminated, truncated, _ = env.step(action)
            steps += 1
            for x in (env.pursuer_positions, env.pursuer_velocities, env.evader_position, obs, np.float64(reward),
                      env.patrol_speeds, env.sensing_radii):
                h.update(np.ascontiguousarray(x).tobytes())
            done = terminated or truncated
    return {"sha256": h.hexdigest(), "steps": steps}


def digests_in(checkout: Path, episodes: int) -> list[dict]:
    """Every case's digest, played by ``checkout``'s code in a process of its own."""
    python = checkout / ".venv" / "bin" / "python"
    out = subprocess.run([str(python if python.is_file() else sys.executable), __file__, "--digests-only",
                          "--episodes", str(episodes)], cwd=checkout, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(checkout)}, check=True)
    return json.loads(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--baseline", type=Path, help="another checkout of cep (e.g. a git worktree)")
    parser.add_argument("--episodes", type=int, default=150, help="episodes a case")
    parser.add_argument("--digests-only", action="store_true", help="print this checkout's digests and stop")
    parser.add_argument("--out", type=Path, help="also write the JSON here")
    args = parser.parse_args()
    if args.digests_only:
        print(json.dumps([digest(case, args.episodes) for case in cases()]))
        return
    if args.baseline is None:
        parser.error("--baseline <another checkout> is needed (or --digests-only)")
    from cep.runs.records import code_version  # here, not at the top: --digests-only imports the other checkout's cep

    here = Path(__file__).resolve().parents[1]
    # before the minutes of playing; only cep/ decides the episodes
    commits = {"this": code_version(here, ["cep"]), "baseline": code_version(args.baseline, ["cep"])}
    ours, theirs = digests_in(here, args.episodes), digests_in(args.baseline.resolve(), args.episodes)
    rows = [{**case, "steps": a["steps"], "same": a == b} for case, a, b in zip(cases(), ours, theirs)]
    report = {**commits, "episodes_a_case": args.episodes,
              "cases": len(rows), "steps": sum(r["steps"] for r in rows),
              "cases_differing": sum(not r["same"] for r in rows), "rows": rows}
    text = json.dumps(report, indent=1)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
