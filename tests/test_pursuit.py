"""Pursuit strategies on constructed states (commands computed by hand), their contract, and the env's use of them."""

import math

import numpy as np
import pytest

from cep.agents.planner import PotentialField
from cep.agents.policies import PlannerPolicy
from cep.runs.config import TrainRun
from cep.runs.episodes import episodes_digest, seed_bank
from cep.sim.arena import Arena
from cep.sim.checks import ParameterError
from cep.sim.pursuit import (STRATEGIES, Commanded, Converge, Guard, Intercept, Mixture, PaperPursuit,
                             PursuitSituation, interception_points, pursuit_strategy)


def situation(positions, velocities, evader=(0.0, 0.0), evader_velocity=(0.0, 0.0), patrol=None, radii=None,
              chase=10.0):
    positions = np.array(positions, dtype=float).reshape(-1, 2)
    m = len(positions)
    return PursuitSituation(3, positions, np.array(velocities, dtype=float).reshape(-1, 2),
                            np.full(m, 5.0) if patrol is None else np.array(patrol, float),
                            np.full(m, 10.0) if radii is None else np.array(radii, float), chase,
                            np.array(evader, float), np.array(evader_velocity, float), 0.1)


def test_the_paper_chases_what_it_senses_and_keeps_patrolling_otherwise():
    s = situation([[6.0, 8.0], [30.0, 0.0]], [[1.0, 0.0], [0.0, -2.0]])
    commanded, chasing = PaperPursuit().commands(s)
    np.testing.assert_allclose(commanded, [[-6.0, -8.0], [0.0, -5.0]])  # 10 m/s at the evader; patrol at 5 m/s
    np.testing.assert_array_equal(chasing, [True, False])


@pytest.mark.parametrize("chase, expected_tau", [
    (20.0, (-300 + math.sqrt(300**2 + 4 * 175 * 200)) / 350),  # 175 tau^2 + 300 tau - 200 = 0
    (10.0, None),  # 125 tau^2 - 300 tau + 200 = 0 has no root: the evader outruns it; chase its position
])
def test_intercept_heads_for_the_constant_velocity_lead(chase, expected_tau):
    # the evader at the origin moving east at 15 m/s; a pursuer at (10, -10): |(15 tau - 10, 10)| = chase * tau
    s = situation([[10.0, -10.0]], [[0.0, 1.0]], evader_velocity=(15.0, 0.0), radii=[20.0], chase=chase)
    commanded, chasing = Intercept().commands(s)
    target = np.array([15.0 * expected_tau, 0.0]) if expected_tau is not None else np.zeros(2)
    offset = target - s.positions[0]
    np.testing.assert_allclose(commanded[0], chase * offset / np.hypot(*offset), rtol=1e-12)
    assert chasing[0]
    if expected_tau is not None:  # the meeting point is reached by both at the same time
        assert np.hypot(*offset) == pytest.approx(chase * expected_tau)


def test_interception_of_a_standing_evader_is_its_position():
    np.testing.assert_allclose(interception_points(np.array([[3.0, 4.0]]), 10.0, np.array([1.0, 1.0]), np.zeros(2)),
                               [[1.0, 1.0]])


def test_guard_stations_are_equally_spaced_inside_the_boundary_and_held():
    guard = Guard(inset=5.0)
    guard.start(Arena.build("rect200"), 4)
    assert {tuple(p) for p in np.round(guard.stations, 9)} == {(95.0, 95.0), (-95.0, 95.0), (-95.0, -95.0),
                                                               (95.0, -95.0)}
    far = guard.stations + np.array([[0.0, -0.3], [50.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    s = situation(far, np.ones((4, 2)), evader=(500.0, 500.0), patrol=[5.0, 5.0, 5.0, 5.0])
    commanded, chasing = guard.commands(s)
    np.testing.assert_allclose(commanded[0], [0.0, 3.0])  # 0.3 m short: arrives this step (0.3 / 0.1 s), no faster
    np.testing.assert_allclose(np.hypot(*commanded[1]), 5.0)  # 50 m away: its patrol speed, straight there
    np.testing.assert_allclose(commanded[2:], 0.0)  # on station: holds
    assert not chasing.any()
    near = situation(far, np.ones((4, 2)), evader=tuple(far[1] + [3.0, 4.0]))
    commanded, chasing = guard.commands(near)
    np.testing.assert_allclose(commanded[1], [6.0, 8.0])  # 10 m/s at the evader 5 m away
    np.testing.assert_array_equal(chasing, [False, True, False, False])


def test_a_pursuer_a_subnormal_length_from_its_station_holds_instead_of_overflowing():
    # 1e-310 m from its station: speed / distance overflows to inf, and 0 * inf is the NaN the env refuses
    guard = Guard(inset=5.0)
    guard.start(Arena.build("rect200"), 4)
    s = situation(guard.stations + np.array([[1e-310, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]), np.ones((4, 2)),
                  evader=(500.0, 500.0))
    with np.errstate(all="raise"):
        commanded, _ = guard.commands(s)
    np.testing.assert_array_equal(commanded, 0.0)
    still = situation([[0.0, 50.0]], [[1e-310, 0.0]], evader=(500.0, 500.0))
    with np.errstate(all="raise"):
        commanded, _ = Intercept().commands(still)  # patrol of a pursuer with no heading: it stands
    np.testing.assert_array_equal(commanded, 0.0)


def test_converge_shares_a_sighting_within_the_radius():
    # A senses the evader (8 m); B is 25 m from A, beyond its own range; C is 60 m from A
    s = situation([[8.0, 0.0], [8.0, 25.0], [8.0, 60.0]], [[0.0, 1.0], [0.0, 1.0], [1.0, 0.0]])
    commanded, chasing = Converge(radius=30.0).commands(s)
    np.testing.assert_allclose(commanded[0], [-10.0, 0.0])
    np.testing.assert_allclose(commanded[1], 10.0 * np.array([-8.0, -25.0]) / math.hypot(8.0, 25.0))
    np.testing.assert_allclose(commanded[2], [5.0, 0.0])  # heard nothing: patrols
    np.testing.assert_array_equal(chasing, [True, True, False])


@pytest.mark.parametrize("name", STRATEGIES)
def test_an_evader_no_pursuer_senses_or_hears_of_does_not_change_what_they_do(name):
    strategy = pursuit_strategy(name)
    strategy.start(Arena.build("rect200"), 3)
    positions, velocities = [[-50.0, -50.0], [0.0, -60.0], [40.0, 40.0]], [[1.0, 2.0], [-3.0, 0.0], [0.0, 4.0]]
    outcomes = [strategy.commands(situation(positions, velocities, evader=e, evader_velocity=v))
                for e, v in (((90.0, 90.0), (1.0, 0.0)), ((-95.0, 95.0), (0.0, -9.0)), ((20.0, -5.0), (3.0, 3.0)))]
    for commanded, chasing in outcomes[1:]:
        np.testing.assert_array_equal(commanded, outcomes[0][0])
        assert not chasing.any()


def test_the_env_plays_the_paper_rule_through_a_strategy_object_bit_for_bit():
    class Slow(PaperPursuit):  # not the compiled fast path: the strategy's own commands
        pass

    kwargs = TrainRun(pursuers=40, speed_ratio=1.0, sensing_ratio=1.0).env_kwargs()
    seeds, planner = seed_bank(1_000_000, 12), PlannerPolicy(PotentialField())
    assert episodes_digest({**kwargs, "pursuit": Slow()}, planner, seeds) == episodes_digest(kwargs, planner, seeds)
    assert episodes_digest({**kwargs, "pursuit": "intercept"}, planner, seeds) != episodes_digest(kwargs, planner,
                                                                                                   seeds)


def test_commands_are_clipped_to_the_speed_limit_and_bad_ones_refused(make_env, still_pursuer):
    class TooFast:
        name = "too_fast"

        def start(self, arena, n):
            pass

        def commands(self, s):
            return np.tile([300.0, 400.0], (len(s.positions), 1)), np.zeros(len(s.positions), bool)

    env = make_env(n_pursuers=0, pursuit=TooFast())
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(-50.0, -50.0)]})
    env.step(np.zeros(2, np.float32))
    np.testing.assert_allclose(env.unwrapped.pursuer_positions[0], [-50.0 + 0.6, -50.0 + 0.8])  # 10 m/s for 0.1 s

    class Broken(TooFast):
        def commands(self, s):
            return np.full((len(s.positions), 2), np.nan), np.zeros(len(s.positions), bool)

    env = make_env(n_pursuers=3, pursuit=Broken())
    env.reset(seed=0)
    with pytest.raises(ValueError, match="commanded a NaN or infinite velocity"):
        env.step(np.zeros(2, np.float32))


def test_commanded_pursuers_take_the_external_velocities():
    strategy = Commanded(PaperPursuit(), controlled=(1,))
    strategy.external = np.array([[0.0, 0.0], [3.0, -4.0]])
    s = situation([[6.0, 8.0], [2.0, 0.0]], [[1.0, 0.0], [0.0, 1.0]])
    commanded, chasing = strategy.commands(s)
    np.testing.assert_allclose(commanded, [[-6.0, -8.0], [3.0, -4.0]])
    np.testing.assert_array_equal(chasing, [True, True])


def test_a_bad_strategy_is_refused_by_name(compose):
    with pytest.raises(ParameterError, match=r"pursuit='hunt': must be one of paper, intercept, guard, converge"):
        pursuit_strategy("hunt")
    with pytest.raises(ParameterError, match=r"pursuit=3: must be one of"):
        pursuit_strategy(3)
    with pytest.raises(Exception, match=r"pursuit.radius=0: must be a finite number > 0"):
        compose("pursuit=converge", "pursuit.radius=0")
    assert compose("pursuit=intercept").env_kwargs()["pursuit"] == {"_target_": "cep.sim.pursuit.Intercept"}
    assert "pursuit" not in compose("pursuit=paper").env_kwargs()  # the paper's: the env's default


def test_the_strategies_by_name_are_the_config_groups_and_each_builds_its_class(study):
    """conf/pursuit/ is the registry: the env's names and the studies' lists are its options."""
    from omegaconf import OmegaConf

    from cep.runs.groups import CONF_DIR, group_options

    assert set(group_options("pursuit")) == {*STRATEGIES, "learned", "strongest", "strongest_plain"}  # learned ones
    for name, cls in STRATEGIES.items():
        target = OmegaConf.load(CONF_DIR / "pursuit" / f"{name}.yaml")["_target_"]
        assert target == f"{cls.__module__}.{cls.__name__}"
    oracle, pursuit = study("oracle"), study("pursuit")

    assert sorted(pursuit.STRATEGIES) == group_options("pursuit")
    assert set(oracle.STRATEGIES) == set(group_options("pursuit")) - {"learned"}


def test_a_mixture_plays_one_member_per_episode_fixed_by_the_seed_and_commands_as_it():
    mixture = Mixture(strategies=("paper", "intercept", {"_target_": "cep.sim.pursuit.Converge", "radius": 50.0}))
    assert isinstance(mixture.members[2], Converge) and mixture.members[2].radius == 50.0 and mixture.memoryless
    rng = np.random.default_rng(0)
    positions, velocities = [[0.0, 3.0], [4.0, 0.0], [30.0, 30.0]], [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
    counts = np.zeros(3)
    for _ in range(600):
        state = situation(positions, velocities, evader=(0.0, 0.0), evader_velocity=(2.0, 1.0),
                          patrol=rng.uniform(5.0, 10.0, 3))
        k = mixture.playing(state)
        counts[k] += 1
        later = state._replace(t=state.t + 50, evader_position=np.array([1.0, 1.0]))  # the speeds stay: the same
        assert mixture.playing(later) == k
        for got, expected in zip(mixture.commands(state), mixture.members[k].commands(state)):
            np.testing.assert_array_equal(got, expected)
    assert counts.min() > 150  # uniform over 3 members: 200 each expected
    with pytest.raises(ParameterError, match=r"pursuit.strategies=\[\]: must name at least one strategy"):
        Mixture(strategies=())
    members = "paper, intercept, guard, converge"
    with pytest.raises(ParameterError, match=rf"pursuit.strategies='noone': must be one of {members}$"):
        Mixture(strategies=("paper", "noone"))


@pytest.mark.parametrize("name", ["strongest", "strongest_plain"])
def test_the_strongest_learned_pursuers_are_a_strategy_by_name(compose, name):
    from cep.agents.learned_pursuit import LearnedPursuit
    from cep.sim.env import ConfinementEscapeEnv

    env = ConfinementEscapeEnv(**compose(f"pursuit={name}", "pursuers=10").env_kwargs())
    assert isinstance(env.pursuit, LearnedPursuit) and env.pursuit.name == name
    env.reset(seed=0)
    before = env.pursuer_positions.copy()
    env.step(PotentialField().action(env.sensed))
    assert not np.array_equal(env.pursuer_positions, before)  # the policy moves them
