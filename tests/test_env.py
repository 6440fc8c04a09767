import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import cep
from cep.sim.env import ConfinementEscapeEnv
from cep.sim.reward import predict_reward

ZERO = np.zeros(2, dtype=np.float32)


@pytest.mark.parametrize("arena", ["rect200", "circle", "l_shape", "star"])
def test_gymnasium_and_sb3_checkers_pass(arena, make_env):
    gym_check_env(make_env(arena=arena).unwrapped)
    sb3_check_env(make_env(arena=arena), warn=True)


def test_registered_with_a_time_limit_of_t_max(make_env):
    env = make_env(t_max=50, n_pursuers=0)
    assert isinstance(env.unwrapped, ConfinementEscapeEnv)
    env.reset(seed=0, options={"evader": [0.0, 0.0]})
    for k in range(1, 51):
        _, _, terminated, truncated, info = env.step(ZERO)
        if k < 50:
            assert not (terminated or truncated)
    assert truncated and not terminated and info["timed_out"] and info["step"] == 50


def test_default_time_out_is_300_steps(make_env):
    env = make_env(n_pursuers=0)
    env.reset(seed=0, options={"evader": [0.0, 0.0]})
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(ZERO)
        steps += 1
        if terminated or truncated:
            break
    assert steps == 300 and truncated and info["timed_out"] and not info["is_success"]


def _rollout(make_env, seed, steps=400):
    env = make_env()
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(123)
    trace = [(obs, 0.0, info)]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        trace.append((obs, reward, info))
        if terminated or truncated:
            obs, info = env.reset()
            trace.append((obs, 0.0, info))
    return trace, env.unwrapped


def test_same_seed_is_bitwise_identical_and_another_seed_differs(make_env):
    a, env_a = _rollout(make_env, 7)
    b, env_b = _rollout(make_env, 7)
    assert len(a) == len(b)
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b):
        assert np.array_equal(oa, ob) and ra == rb and ia == ib
    assert np.array_equal(env_a.pursuer_positions, env_b.pursuer_positions)
    c, env_c = _rollout(make_env, 8, steps=5)
    assert not np.array_equal(a[0][0], c[0][0])  # another evader start: another first observation
    assert not np.array_equal(env_a.patrol_speeds, env_c.patrol_speeds)


def test_random_starts_follow_the_spec(make_env):
    env = make_env()
    inner = env.unwrapped
    for seed in range(5):
        env.reset(seed=seed)
        e, p = inner.evader_position, inner.pursuer_positions
        assert np.all(np.abs(e) <= 10)  # evader uniform in Omega
        assert p.shape == (30, 2) and np.all((np.abs(p[:, 0]) > 10) | (np.abs(p[:, 1]) > 10))
        speeds = np.hypot(inner.pursuer_velocities[:, 0], inner.pursuer_velocities[:, 1])
        assert np.all((speeds >= 5) & (speeds <= 10))
        assert np.all(inner.sensing_radii == 10.0)


@pytest.mark.parametrize("bad", [[math.nan, 0.0], [0.0, math.inf], [-math.inf, 1.0]])
def test_nan_and_inf_actions_are_refused(bad, make_env):
    env = make_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN or inf"):
        env.unwrapped.step(np.array(bad))


def test_wrong_action_shape_and_step_order():
    env = ConfinementEscapeEnv(n_pursuers=0)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(ZERO)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    env.reset(seed=0, options={"evader": [99.0, 0.0]})
    env.step(np.array([1.0, 0.0]))
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(ZERO)


@pytest.mark.parametrize("kwargs, message", [
    (dict(n_pursuers=-1), r"n_pursuers=-1: must be an integer in \[0, 1000\]"),
    (dict(n_pursuers=1001), r"n_pursuers=1001: must be an integer in \[0, 1000\]"),
    (dict(n_rays=100_000_000), r"n_rays=100000000: must be an integer in \[1, 3600\]"),
    (dict(pursuer_max_speed=1e10), r"pursuer_max_speed=10000000000.0: must be <= 320 m/s with dt=0.1 s"),
    (dict(dt=1e6), r"pursuer_max_speed=10.0: must be <= 3.2e-05 m/s with dt=1e\+06 s"),
    (dict(n_pursuers=2.5), "n_pursuers=2.5: must be an integer"),
    (dict(pursuer_min_speed=12.0), r"pursuer_min_speed=12.0: must be a finite number in \[0, 10\]"),
    (dict(evader_max_speed=math.nan), "evader_max_speed=nan: must be a finite number > 0"),
    (dict(dt=0.0), "dt=0.0: must be a finite number > 0"),
    (dict(pursuer_radius=5e-324), "pursuer_radius=5e-324: must be a finite number >= 0.001"),
    (dict(n_rays=0), r"n_rays=0: must be an integer in \[1, 3600\]"),
    (dict(t_max=0), "t_max=0"),
    (dict(ray_frame="body"), "ray_frame='body': must be one of world, heading"),
    (dict(observation="sum"), "observation='sum': must be one of state, channels, motion"),
    (dict(reward_sign=2), "reward_sign=2"),
    (dict(lidar_weight=0.0, boundary_weight=0.0), r"lidar_weight \+ boundary_weight=0.0: must be > 0"),
    (dict(lidar_weight=-1.0), "lidar_weight=-1.0: must be a finite number >= 0"),
    (dict(pursuer_sensing_radius_min=20.0), "pursuer_sensing_radius_min=20.0"),
    (dict(render_mode="human"), "render_mode='human'"),
    (dict(arena=[(0, 0), (10, 10), (10, 0), (0, 10)]), "Self-intersection"),
    (dict(start_center=(95.0, 0.0)), "start region"),
    (dict(max_boundary_distance=-1.0), "max_boundary_distance"),
])
def test_bad_parameters_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ConfinementEscapeEnv(**kwargs)


@pytest.mark.parametrize("options, message", [
    ({"evader": [0, 0], "seed": 3}, "unknown reset option"),
    ({"evader": [150.0, 0.0]}, "outside the arena"),
    ({"evader": [math.nan, 0.0]}, "finite"),
    ({"evader": [1.0]}, "evader"),
    ({"pursuers": [{"heading": 0.0}]}, "position"),
    ({"pursuers": [{"position": [20, 20], "colour": "red"}]}, "unknown key"),
    ({"pursuers": [{"position": [20, 20], "speed": -1.0}]},
     r"pursuers\[0\].speed=-1.0: must be a finite number in \[0, 320\]"),
    ({"pursuers": [{"position": [20, 20], "speed": 1e12}]}, r"pursuers\[0\].speed=1000000000000.0"),
    ({"pursuers": [{"position": [500, 20]}]}, "outside the arena"),
    ({"pursuers": {"position": [20, 20]}}, "list"),
])
def test_bad_reset_options_are_named(options, message):
    env = ConfinementEscapeEnv()
    with pytest.raises(ValueError, match=message):
        env.reset(seed=0, options=options)


def test_escape_on_crossing_the_boundary(make_env):
    env = make_env(n_pursuers=0)
    env.reset(seed=0, options={"evader": [95.0, 0.0]})
    outcomes = [env.step(np.array([1.0, 0.0], dtype=np.float32)) for _ in range(4)]
    assert [o[2] for o in outcomes] == [False, False, False, True]  # 96.5, 98, 99.5, then 101: outside
    _, reward, _, _, info = outcomes[-1]
    assert info["is_success"] and not info["captured"] and info["step"] == 4
    assert reward == pytest.approx(0.0, abs=1e-12)  # a full-speed move across: the signed d_b keeps r_b = 0


def test_the_evader_passes_through_the_wall_of_a_non_convex_arena(make_env):
    env = make_env(arena="l_shape", n_pursuers=0)
    env.reset(seed=0, options={"evader": [15.0, 50.0]})
    _, _, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert not info["is_success"]  # 16.5: still inside
    for _ in range(3):
        _, _, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert terminated and info["is_success"]  # 21 m: inside the notch, which is outside the arena


@pytest.mark.parametrize("y, captured", [(0.99, True), (1.01, False)])
def test_capture_at_the_radius_during_a_step(y, captured, make_env, still_pursuer):
    # A patrolling pursuer passes the still evader at a closest distance y. It is at x = -0.5 after
    # step 5 and x = +0.5 after step 6, both 1.11 m away: only the in-step test sees y < 1.
    env = make_env(n_pursuers=0)
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(-5.5, y, 0.0, 10.0)]})
    for step in range(1, 9):
        _, _, terminated, _, info = env.step(ZERO)
        assert info["nearest_pursuer_distance"] > 1.0
        if terminated:
            break
    if captured:
        assert terminated and info["captured"] and not info["is_success"] and step == 6
    else:
        assert not terminated and not info["captured"] and step == 8


def test_chase_at_top_speed_then_resume_patrol_at_own_speed(make_env, still_pursuer):
    env = make_env(n_pursuers=0)
    inner = env.unwrapped
    # a 5 m/s pursuer 8 m east, heading north, senses the evader (radius 10) and chases at Vp_max = 10
    env.reset(seed=0, options={"evader": [0.0, 0.0],
                               "pursuers": [still_pursuer(8.0, 0.0, math.pi / 2, 5.0, sensing_radius=10.0)]})
    env.step(ZERO)
    np.testing.assert_allclose(inner.pursuer_velocities[0], [-10.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(inner.pursuer_positions[0], [7.0, 0.0], atol=1e-9)
    assert inner.chasing[0]
    west = np.array([-1.0, 0.0], dtype=np.float32)
    for _ in range(7):  # the evader flees west at 15 m/s: the 7 m gap opens by 0.5 m a step, to 10.5 m
        env.step(west)
        assert inner.chasing[0]
    assert np.hypot(*(inner.pursuer_positions[0] - inner.evader_position)) == pytest.approx(10.5, abs=1e-9)
    env.step(west)
    assert not inner.chasing[0]  # lost: it patrols on, on its chase heading, at its own speed
    np.testing.assert_allclose(inner.pursuer_velocities[0], [-5.0, 0.0], atol=1e-9)


def test_pursuers_pass_through_each_other(make_env, still_pursuer):
    env = make_env(n_pursuers=0)
    inner = env.unwrapped
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [
        still_pursuer(-50.0, 50.0, 0.0, 10.0), still_pursuer(-40.0, 50.0, math.pi, 10.0)]})
    for _ in range(10):
        env.step(ZERO)
    np.testing.assert_allclose(inner.pursuer_positions, [[-40.0, 50.0], [-50.0, 50.0]], atol=1e-9)


def test_deflection_at_a_wall_keeps_the_speed_and_mirrors_the_angle(make_env, still_pursuer):
    env = make_env(n_pursuers=0)
    inner = env.unwrapped
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(95.0, 0.0, math.radians(30), 10.0)]})
    headings = []
    for _ in range(10):
        env.step(ZERO)
        vx, vy = inner.pursuer_velocities[0]
        headings.append(math.degrees(math.atan2(vy, vx)))
        assert math.hypot(vx, vy) == pytest.approx(10.0, abs=1e-9)
    assert headings[0] == pytest.approx(30.0, abs=1e-9) and headings[-1] == pytest.approx(150.0, abs=1e-9)
    assert inner.pursuer_positions[0][0] < 99.5


def test_info_counts_and_distances(make_env, still_pursuer):
    env = make_env(n_pursuers=0)
    _, info = env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [
        still_pursuer(10.0, 0.0), still_pursuer(0.0, -14.0), still_pursuer(-16.0, 0.0)]})
    assert info["n_detected"] == 2 and info["nearest_pursuer_distance"] == pytest.approx(10.0)
    assert set(info) >= {"is_success", "captured", "timed_out", "step", "nearest_pursuer_distance", "n_detected"}


def test_heading_frame_rotates_the_rays(make_env):
    env = make_env(n_pursuers=0, ray_frame="heading", n_rays=4, observation="state")
    env.reset(seed=0, options={"evader": [0.0, 50.0]})
    obs, *_ = env.step(np.array([0.0, 1.0], dtype=np.float32))  # heading north: ray 0 points north
    world = make_env(n_pursuers=0, n_rays=4, observation="state")
    world.reset(seed=0, options={"evader": [0.0, 50.0]})
    obs_w, *_ = world.step(np.array([0.0, 1.0], dtype=np.float32))
    np.testing.assert_allclose(obs, np.roll(obs_w, -1), atol=1e-6)


def test_channels_observation_holds_the_two_sensors_and_the_time_factor_unsummed(make_env, still_pursuer):
    # env.observation=channels (beyond the paper): (D_l, D_b, t_f); the dynamics are those of the paper's state
    start = {"evader": [0.0, 0.0], "pursuers": [still_pursuer(10.0, 0.0)]}
    channels, state = make_env(n_rays=8), make_env(n_rays=8, observation="state")  # the default: channels
    obs_c, _ = channels.reset(seed=0, options=start)
    obs_s, _ = state.reset(seed=0, options=start)
    assert obs_c.shape == (17,) and obs_c[0] == pytest.approx(9.0 / 15.0)  # ray 0 (east): z = 10 - its 1 m radius
    assert obs_c[16] == 0.5
    for _ in range(3):
        obs_c, *_ = channels.step(np.array([0.0, 1.0], dtype=np.float32))
        obs_s, *_ = state.step(np.array([0.0, 1.0], dtype=np.float32))
    inner = channels.unwrapped
    assert channels.observation_space.contains(obs_c)
    np.testing.assert_array_equal(obs_c[:8], inner.lidar_levels.astype(np.float32))
    np.testing.assert_array_equal(obs_c[8:16], inner.boundary_levels.astype(np.float32))
    assert obs_c[16] == np.float32((1 - 3 / 300) / 2)
    np.testing.assert_array_equal(inner.evader_position, state.unwrapped.evader_position)
    np.testing.assert_allclose(obs_s, obs_c[16] * (obs_c[:8] + obs_c[8:16]) / 2, atol=1e-6)


def test_motion_observation_is_the_channels_then_the_previous_steps_lidar(make_env, still_pursuer):
    # env.observation=motion (beyond the paper): (D_l, D_b, t_f, previous D_l); at reset the previous D_l is its own
    start = {"evader": [0.0, 0.0], "pursuers": [still_pursuer(10.0, 0.0)]}
    motion, channels = make_env(n_rays=8, observation="motion"), make_env(n_rays=8, observation="channels")
    obs_m, _ = motion.reset(seed=0, options=start)
    obs_c, _ = channels.reset(seed=0, options=start)
    assert obs_m.shape == (25,) and motion.observation_space.shape == (25,)
    np.testing.assert_array_equal(obs_m[:17], obs_c)
    np.testing.assert_array_equal(obs_m[17:], obs_c[:8])
    for step in range(3):  # north at 15 m/s: after the first 1.5 m, ray 0 (east, y = 1.5) passes the 1 m pursuer
        previous = obs_m[:8].copy()
        obs_m, *_ = motion.step(np.array([0.0, 1.0], dtype=np.float32))
        obs_c, *_ = channels.step(np.array([0.0, 1.0], dtype=np.float32))
        np.testing.assert_array_equal(obs_m[:17], obs_c)
        np.testing.assert_array_equal(obs_m[17:], previous)
        assert motion.observation_space.contains(obs_m)
        if step == 0:  # the echo gone from ray 0, and still in the previous step's
            assert obs_m[0] == 1.0 and obs_m[17] == pytest.approx(9.0 / 15.0)


SLIT = [(-100, -100), (100, -100), (100, 100), (0.25, 100), (0.25, 40), (-0.25, 40), (-0.25, 100), (-100, 100)]


def test_a_step_across_a_slit_thinner_than_the_step_escapes(make_env):
    # docs/spec.md §1: from (-0.75, 50) to (0.75, 50) the path crosses the 0.5 m wide outside slit x in [-0.25, 0.25]
    env = make_env(arena=SLIT, n_pursuers=0, escape_bonus=10.0)
    inner = env.unwrapped
    env.reset(seed=0, options={"evader": [-0.75, 50.0]})
    assert inner.boundary.contains(np.array([0.75, 50.0]))  # the end of the step is inside again
    predicted = predict_reward(inner.sensed, np.array([1.0, 0.0]), inner.boundary, inner.reward_params)
    _, reward, terminated, _, info = env.step(np.array([1.0, 0.0]))  # 15 m/s * 0.1 s = 1.5 m east
    assert terminated and info["is_success"] and not info["captured"]
    assert reward == pytest.approx(predicted) and reward > 5.0  # the estimator sees the same escape


def test_a_path_along_the_inside_of_a_slit_does_not_escape(make_env):
    env = make_env(arena=SLIT, n_pursuers=0)
    env.reset(seed=0, options={"evader": [-1.0, 45.0]})
    _, _, terminated, _, info = env.step(np.array([0.0, 1.0], dtype=np.float32))  # north, 0.75 m beside the slit
    assert not terminated and not info["is_success"]


def random_star(rng, n=40):
    """A star-convex polygon about the origin: n vertices at sorted random angles and random radii (spiky)."""
    angles = np.sort(rng.uniform(0, 2 * np.pi, n))
    radii = rng.uniform(25.0, 110.0, n)
    return np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]).tolist()


def test_pursuers_stay_inside_spiky_arenas_and_bounce_only_on_walls(make_env):
    import shapely

    from cep.agents.planner import PotentialField

    rng = np.random.default_rng(2026)
    planner = PotentialField()
    steps = bounces = 0
    for _ in range(10):
        env = make_env(arena=random_star(rng), n_pursuers=30, pursuer_max_speed=15.0, pursuer_min_speed=7.5)
        inner = env.unwrapped
        polygon = inner.arena.polygon
        for episode in range(20):
            env.reset(seed=episode)
            while True:
                p0, v0 = inner.pursuer_positions.copy(), inner.pursuer_velocities.copy()
                action = planner.action(inner.sensed) if episode % 2 else np.zeros(2)  # half stand still
                _, _, terminated, truncated, _ = env.step(action)
                p1, v1, chasing = inner.pursuer_positions, inner.pursuer_velocities, inner.chasing
                assert shapely.contains_xy(polygon, p1[:, 0], p1[:, 1]).all(), "a pursuer centre left the arena"
                steps += len(p1)
                # a patrolling pursuer that changed heading must have been within reach of a wall
                patrol = ~chasing & (np.hypot(*v0.T) > 0)
                cross = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]  # 2-D cross (np.cross of 2-D: deprecated)
                turned = patrol & (np.abs(cross) > 1e-6 * np.hypot(*v0.T) * np.hypot(*v1.T))
                for i in np.flatnonzero(turned):
                    reach = inner.pursuer_radius + np.hypot(*v0[i]) * inner.dt
                    near = min(abs(inner.boundary.nearest(p)[0]) for p in (p0[i], p1[i]))
                    assert near <= reach + 1e-9, f"a bounce {near:.2f} m from the nearest wall"
                    bounces += 1
                if terminated or truncated:
                    break
    assert steps > 100_000 and bounces > 1000, (steps, bounces)  # the test saw plenty of both


TRACE_CODE = """
import hashlib, sys
import numpy as np
import gymnasium as gym
import cep

def trace(env, seed):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    digest = hashlib.sha256(obs.tobytes())
    while True:
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        digest.update(obs.tobytes())
        digest.update(np.float64(reward).tobytes())
        digest.update(env.unwrapped.pursuer_positions.tobytes())
        digest.update(repr(sorted(info.items())).encode())
        if terminated or truncated:
            return digest.hexdigest()
"""


@pytest.mark.slow
def test_the_thousandth_episode_of_a_process_equals_the_first_of_a_fresh_one(root):
    import subprocess
    import sys

    namespace = {}
    exec(TRACE_CODE, namespace)
    env = gym.make(cep.ENV_ID, arena="l_shape")
    for seed in range(999):  # 999 other episodes first: contacts, spatial indexes and buffers get a history
        namespace["trace"](env, 10_000 + seed)
    late = namespace["trace"](env, 7)
    fresh = subprocess.run([sys.executable, "-c", TRACE_CODE + "\nenv = gym.make(cep.ENV_ID, arena='l_shape')\n"
                            "print(trace(env, 7))"], cwd=root, capture_output=True, text=True, timeout=300)
    assert fresh.returncode == 0, fresh.stderr[-2000:]
    assert late == fresh.stdout.strip()


def test_a_non_finite_body_state_stops_the_episode(make_env):
    env = make_env(n_pursuers=3)
    inner = env.unwrapped
    env.reset(seed=0)
    inner.world.step(np.full((3, 2), np.nan), (0.0, 0.0))  # pymunk itself would carry the NaN on silently
    with pytest.raises(RuntimeError, match="non-finite"):
        env.step(ZERO)
