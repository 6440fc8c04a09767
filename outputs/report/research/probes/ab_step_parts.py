"""A/B in one process: the parts of a step that 2026-12-17's speed-ups changed, old way against new, interleaved.

    python outputs/report/research/probes/ab_step_parts.py [steps]

The machine's speed drifts by minutes, so two checkouts timed one after the other do not compare; here each part
is timed both ways on the same state within microseconds, in alternating order, on the states of planner episodes
(30 pursuers, the default cell; the deployed comparison with the default lookahead 2). The old ways are the code of
c0f23f9: ``pymunk.batch.get_space_bodies`` / ``set_space_bodies`` per call, the LIDAR's query with the filter as
pymunk's tuple (converted on every call; now a C struct built once), and the scaffold's five calls an env (``planner.action``, two ``predict_reward``, two
``predicted_return``). Both ways give the same numbers (asserted on every step). Prints JSON.
"""

import json
import sys
import time

import gymnasium as gym
import numpy as np
import pymunk.batch as pbatch

import cep
from cep.agents.lookahead import compare_with_planner, predicted_return
from cep.agents.planner import PotentialField
from cep.runs.config import EvaluateRun, check_environment
from cep.sim.reward import predict_reward
from cep.sim.sensors import cast_rays
from cep.sim.world import _PLACE, PURSUER_QUERY_FILTER, _cp, _ffi

PLANNER = PotentialField()


def old_state(world):
    world._read_buffer.clear()
    pbatch.get_space_bodies(world.space, _PLACE, world._read_buffer)
    rec = np.frombuffer(world._read_buffer.float_buf(), dtype=np.float64).reshape(-1, 4).copy()
    p = rec[world._rows]
    return p[:, 0:2], p[:, 2:4], rec[world._evader_row, 0:2]


def old_write(world):
    pbatch.set_space_bodies(world.space, pbatch.BodyFields.VELOCITY, world._write_buffer)


def old_first_pursuer_hit(world, start, end):  # c0f23f9's World.first_pursuer_hit
    hit = _cp.cpSpaceSegmentQueryFirst(world._cp_space, start, end, 0.0, PURSUER_QUERY_FILTER, world._query_info)
    return world._query_info.alpha if hit != _ffi.NULL else 1.0


def old_cast(world, origin, directions, max_range, cast):
    z = np.full(len(directions), float(max_range))
    start = (float(origin[0]), float(origin[1]))
    for k in cast:
        z[k] = old_first_pursuer_hit(world, start, (start[0] + max_range * directions[k, 0],
                                                    start[1] + max_range * directions[k, 1])) * max_range
    return z


def old_compare(env, actor):
    sensed = env.sensed
    a_p = PLANNER.action(sensed)
    r_r = predict_reward(sensed, actor, env.boundary, env.reward_params)
    r_p = predict_reward(sensed, a_p, env.boundary, env.reward_params)
    s_r = predicted_return(sensed, actor, PLANNER, env.boundary, env.reward_params, 2, 10.0)
    s_p = predicted_return(sensed, a_p, PLANNER, env.boundary, env.reward_params, 2, 10.0)
    return a_p, r_r, r_p, s_r, s_p


def timed(fn, *args):
    start = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - start, out


def main(steps: int) -> None:
    env = gym.make(cep.ENV_ID, **check_environment(EvaluateRun())).unwrapped
    world = env.world
    totals = {f"{part}_{way}": 0.0 for part in ("state", "write", "lidar", "compare") for way in ("old", "new")}
    rays = 0
    rng = np.random.default_rng(0)
    env.reset(seed=1_000_000)
    for k in range(steps + 200):  # the first 200 steps warm both ways (numba, caches) untimed
        cast = env._cast_out[:env.rays_cast].copy()  # the rays the env itself cast for this observation
        actor = rng.uniform(-1, 1, 2).astype(np.float32)
        world._velocities[:] = world._read_state.read()[:, 2:4]  # the writes put back what the bodies have: no-ops
        pairs = {
            "state": ((old_state, world), (world.state,)),
            "write": ((old_write, world), (world._write_velocities.write,)),
            "lidar": ((old_cast, world, env._evader_pos, env._ray_dirs, env.evader_sensing_radius, cast),
                      (cast_rays, world, env._evader_pos, env._ray_dirs, env.evader_sensing_radius, cast)),
            "compare": ((old_compare, env, actor),
                        (compare_with_planner, env.sensed, actor, PLANNER, env.boundary, env.reward_params, 2, 10.0)),
        }
        for part, (old, new) in pairs.items():
            order = [("old", old), ("new", new)] if k % 2 else [("new", new), ("old", old)]
            outs = {}
            for way, call in order:
                seconds, outs[way] = timed(*call)
                if k >= 200:
                    totals[f"{part}_{way}"] += seconds
            if part == "compare":
                assert tuple(outs["new"][1:]) == tuple(outs["old"][1:])
                np.testing.assert_array_equal(outs["new"][0], outs["old"][0])
            elif part == "state":
                for a, b in zip(outs["old"], outs["new"]):
                    np.testing.assert_array_equal(a, b)
            elif part == "lidar":
                np.testing.assert_array_equal(outs["old"], outs["new"])
        rays += len(cast) if k >= 200 else 0
        _, _, terminated, truncated, _ = env.step(PLANNER.action(env.sensed))
        if terminated or truncated:
            env.reset(seed=1_000_001 + k)
    us = {key: round(1e6 * value / steps, 2) for key, value in totals.items()}
    ratios = {part: round(us[f"{part}_new"] / us[f"{part}_old"], 3) for part in ("state", "write", "lidar", "compare")}
    print(json.dumps({"steps": steps, "rays_per_step": round(rays / steps, 2), "us_per_call": us,
                      "new_over_old": ratios}, indent=2))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5000)
