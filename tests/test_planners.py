"""The shipped planners on constructed states, the planner config group, and a planner of plain Python everywhere."""

import math

import numpy as np
import pytest

from cep.agents.lookahead import compare_with_planner
from cep.agents.planner import HeadingSearch, Noisy, Planner, PotentialField, StraightToBoundary, direction, kernel_of
from cep.agents.planner.kernels import state_uniforms
from cep.runs.config import ConfigError
from cep.runs.groups import build_planner, group_option
from cep.sim.types import Sensed


def sensed_of(env):
    return env.unwrapped.sensed


class PythonOnly:
    """A planner without a kernel: the potential field's action, asked through Python."""

    name = "python_pfm"

    def __init__(self):
        self.inner = PotentialField()

    def action(self, sensed):
        return self.inner.action(sensed)


def test_straight_heads_exactly_at_the_nearest_boundary_point(make_env, still_pursuer):
    env = make_env()
    env.reset(seed=0, options={"evader": [30.0, 40.0], "pursuers": [still_pursuer(60.0, 40.0, sensing_radius=50.0)]})
    s = sensed_of(env)
    np.testing.assert_array_equal(s.nearest_boundary_point, [30.0, 100.0])  # rect200: the top wall, 60 m away
    np.testing.assert_array_equal(StraightToBoundary().action(s), np.array([0.0, 1.0], dtype=np.float32))
    env.reset(seed=0, options={"evader": [-3.0, -4.0], "pursuers": [still_pursuer(-3.0, -90.0)]})
    a = StraightToBoundary().action(sensed_of(env))
    np.testing.assert_allclose(a, [0.0, -1.0], atol=1e-7)  # straight down, through the pursuer's line
    # it is the potential field without repulsion
    for seed in range(20):
        env.reset(seed=seed)
        for _ in range(5):
            s = sensed_of(env)
            np.testing.assert_allclose(StraightToBoundary().action(s), PotentialField(k_p=0.0).action(s), atol=1e-7)
            if any(env.step(env.action_space.sample())[2:4]):
                break


def test_noisy_at_zero_is_its_base_bit_for_bit_and_at_one_ignores_it(make_env):
    env = make_env(n_pursuers=40)
    base = PotentialField()
    quiet, loud, third = Noisy(base, p=0.0), Noisy(base, p=1.0, seed=7), Noisy(base, p=0.3, seed=7)
    drawn = 0
    for seed in range(10):
        env.reset(seed=seed)
        for _ in range(30):
            s = sensed_of(env)
            np.testing.assert_array_equal(quiet.action(s), base.action(s))
            u = state_uniforms(7, float(s.t), float(s.evader_position[0]), float(s.evader_position[1]))
            np.testing.assert_array_equal(loud.action(s), np.array([2 * u[1] - 1, 2 * u[2] - 1], dtype=np.float32))
            expected = np.array([2 * u[1] - 1, 2 * u[2] - 1], dtype=np.float32) if u[0] < 0.3 else base.action(s)
            np.testing.assert_array_equal(third.action(s), expected)
            np.testing.assert_array_equal(third.action(s), third.action(s))  # a fixed function of the state
            drawn += u[0] < 0.3
            env.step(base.action(s))
    assert 0.2 < drawn / 300 < 0.4
    assert quiet.name == "noisy_pfm" and kernel_of(Noisy(PythonOnly())) is None


def test_noisy_draws_are_uniform_and_independent_of_the_seed_streams():
    u = np.array([state_uniforms(3, float(t), 0.1 * t, -0.2 * t) for t in range(4000)])
    assert np.all((0 <= u) & (u < 1)) and np.allclose(u.mean(axis=0), 0.5, atol=0.02)
    assert abs(np.corrcoef(u.T)[0, 1]) < 0.05 and abs(np.corrcoef(u.T)[1, 2]) < 0.05
    assert not np.array_equal(state_uniforms(3, 1.0, 2.0, 3.0), state_uniforms(4, 1.0, 2.0, 3.0))


def test_heading_search_without_pursuers_keeps_the_potential_fields_direction(make_env):
    env = make_env(n_pursuers=0)
    env.reset(seed=0, options={"evader": [20.0, 35.0]})
    s = sensed_of(env)
    np.testing.assert_array_equal(HeadingSearch().action(s), PotentialField().action(s))  # straight at the wall


def searched_by_hand(sensed, headings=16, steps=5, margin=3.0):
    """docs/planners.md's rule for `search`, in plain Python: every sensed pursuer chases head-on at the fastest
    sensed speed; of the field's direction and the headings, the safe one nearest the boundary, else the safest."""
    field = np.asarray(direction(sensed.evader_position, sensed.pursuer_positions, sensed.nearest_boundary_point, 1.0,
                                 10.0), float)
    chase = max(math.hypot(*v) for v in sensed.pursuer_velocities)
    step, dt = sensed.reward_params.evader_max_speed * sensed.reward_params.dt, sensed.reward_params.dt
    candidates = [field] + [np.array([math.cos(2 * math.pi * k / headings), math.sin(2 * math.pi * k / headings)])
                            for k in range(headings)]
    best, best_key = None, None
    for heading in candidates:
        e, q, closest = np.array(sensed.evader_position, float), np.array(sensed.pursuer_positions, float), math.inf
        for _ in range(steps):
            e = e + heading * step
            for i in range(len(q)):
                gap = e - q[i]
                d = math.hypot(*gap)
                q[i] = q[i] + gap / d * min(chase * dt, d)
                closest = min(closest, math.hypot(*(e - q[i])))
        signed, _ = sensed.boundary.nearest(e)  # d_b, negative outside: past the wall is best
        progress = -signed
        key = (closest >= margin, progress if closest >= margin else closest)
        if best_key is None or key > best_key:
            best, best_key = heading, key
    return best


def test_heading_search_takes_the_safe_heading_nearest_the_wall(make_env):
    # a pursuer 6 m east, coming west at 10 m/s, between the evader and the east wall 15 m away: the field heads
    # east into it, the search turns aside
    env = make_env(n_pursuers=30)
    env.reset(seed=0, options={"evader": [85.0, 0.0],
                               "pursuers": [{"position": [91.0, 0.0], "heading": math.pi, "speed": 10.0,
                                             "sensing_radius": 0.0}]})
    s = sensed_of(env)
    chosen = HeadingSearch().action(s)
    assert PotentialField().action(s)[0] > 0.9  # the field goes east, at the pursuer
    np.testing.assert_allclose(chosen, searched_by_hand(s), atol=1e-6)
    assert abs(chosen[1]) > 0.3  # it turns aside
    for seed in range(8):  # and on the env's own states
        env.reset(seed=seed)
        for _ in range(40):
            s = sensed_of(env)
            if len(s.pursuer_positions):
                np.testing.assert_allclose(HeadingSearch().action(s), searched_by_hand(s), atol=1e-6)
            if any(env.step(HeadingSearch().action(s))[2:4]):
                break


@pytest.mark.parametrize("horizon", [1, 2, 4])
def test_a_planner_without_a_kernel_is_compared_through_python_with_the_same_numbers(horizon, make_env):
    """Up to the float32 the Python planner returns in the predicted steps, which the compiled one keeps in float64."""
    env = make_env(n_pursuers=40, pursuer_max_speed=15.0).unwrapped
    rng = np.random.default_rng(2)
    for seed in range(12):
        env.reset(seed=seed)
        for _ in range(12):
            actor = rng.uniform(-1, 1, 2).astype(np.float32)
            compiled = compare_with_planner(env.sensed, actor, PotentialField(), env.boundary, env.reward_params,
                                            horizon, 10.0)
            python = compare_with_planner(env.sensed, actor, PythonOnly(), env.boundary, env.reward_params, horizon,
                                          10.0)
            np.testing.assert_array_equal(python.planner_action, compiled.planner_action)
            assert (python.r_r, python.r_p) == (compiled.r_r, compiled.r_p)  # the first step is exact
            assert python.score_r == pytest.approx(compiled.score_r, abs=1e-5)
            assert python.score_p == pytest.approx(compiled.score_p, abs=1e-5)
            _, _, terminated, truncated, _ = env.step(actor)
            if terminated or truncated:
                break


class Counting(PythonOnly):
    calls = 0

    def action(self, sensed):
        self.calls += 1
        return super().action(sensed)


@pytest.mark.parametrize("horizon", [1, 2, 5])
def test_a_rollout_asks_the_planner_once_per_predicted_step_after_the_first_and_none_after_the_last(horizon,
                                                                                                   make_env):
    """Without pursuers and far from the wall no rollout ends early: the planner's own action, then H - 1 actions
    in each of the two rollouts; the written-in ``out`` row is the action returned."""
    env = make_env(n_pursuers=0).unwrapped
    env.reset(seed=0)
    planner, out = Counting(), np.full(2, np.nan, dtype=np.float32)
    c = compare_with_planner(env.sensed, np.zeros(2, np.float32), planner, env.boundary, env.reward_params, horizon,
                             10.0, out=out)
    assert planner.calls == 1 + 2 * (horizon - 1)
    assert c.planner_action is out
    np.testing.assert_array_equal(out, PotentialField().action(env.sensed))


@pytest.mark.parametrize("planner", [PotentialField(), StraightToBoundary(), HeadingSearch(headings=8, steps=3),
                                     Noisy(PotentialField(), p=0.5, seed=3),
                                     # seeds a float64 cannot hold: the compiled planner must still draw Python's
                                     Noisy(PotentialField(), p=0.5, seed=2**53 + 1, name="noisy_2^53+1"),
                                     Noisy(PotentialField(), p=0.5, seed=2**63 - 1, name="noisy_2^63-1")],
                         ids=lambda p: p.name)
def test_every_compiled_planner_is_its_own_action_inside_the_lookahead(planner, make_env):
    env = make_env(n_pursuers=30).unwrapped
    for seed in range(6):
        env.reset(seed=seed)
        for _ in range(15):
            c = compare_with_planner(env.sensed, np.zeros(2, np.float32), planner, env.boundary, env.reward_params,
                                     2, 10.0)
            np.testing.assert_array_equal(c.planner_action, planner.action(env.sensed))
            env.step(c.planner_action)
            if env._done:
                break
    assert isinstance(planner, Planner) and kernel_of(planner) is not None


def test_the_planner_group_builds_each_option_and_names_a_bad_key():
    built = {name: build_planner(group_option("planner", name)) for name in
             ("pfm", "pfm_kb1", "straight", "search", "noisy")}
    assert built["pfm"] == PotentialField() and built["pfm_kb1"] == PotentialField(k_b=1.0, name="pfm_kb1")
    assert built["noisy"] == Noisy(PotentialField(), p=0.3, seed=0) and built["straight"] == StraightToBoundary()
    assert built["search"] == HeadingSearch()
    with pytest.raises(ConfigError, match=r"planner.base.k_b=-2: must be a finite number >= 0"):
        build_planner({**group_option("planner", "noisy"), "base": {"_target_": "cep.agents.planner.PotentialField",
                                                                   "k_b": -2}})
    with pytest.raises(ConfigError, match=r"planner.k_p=1: cep.agents.planner.StraightToBoundary does not take it"):
        build_planner({"_target_": "cep.agents.planner.StraightToBoundary", "k_p": 1})
    with pytest.raises(ConfigError, match=r"planner._target_='nowhere.Planner': cannot be imported"):
        build_planner({"_target_": "nowhere.Planner"})
    with pytest.raises(ConfigError, match=r"planner._target_='numpy.zeros': must build a planner"):
        build_planner({"_target_": "numpy.zeros", "shape": 2})
    with pytest.raises(ConfigError, match=r"planner=.*IAC has no planner"):
        from cep.runs.config import TrainRun

        TrainRun(planner=group_option("planner", "straight"), agent=__import__("cep.runs.config").runs.config
                 .AgentConfig(name="iac")).check()


def test_the_planners_refuse_bad_values_by_name():
    with pytest.raises(ValueError, match=r"p=1.5: must be a finite number in \[0, 1\]"):
        Noisy(PotentialField(), p=1.5)
    with pytest.raises(ValueError, match=r"headings=0: must be an integer in \[1, 360\]"):
        HeadingSearch(headings=0)
    with pytest.raises(ValueError, match=r"base=3: must be a planner"):
        Noisy(3)
    with pytest.raises(ValueError, match="heading search predicts with the arena"):
        HeadingSearch().action(Sensed(0, np.zeros(2), np.zeros((0, 2)), np.zeros((0, 2)), 1.0, np.ones(2)))


def test_a_seed_above_2_53_is_carried_exactly_into_the_compiled_planner():
    from cep.agents.planner.kernels import seed_of_words, seed_words

    for seed in (0, 3, 2**53 + 1, 2**62 + 12345, 2**63 - 1):
        assert int(seed_of_words(*seed_words(seed))) == seed
    assert float(2**53 + 1) == float(2**53)  # what one float64 param did to such a seed
