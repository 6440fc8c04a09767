import numpy as np
import pytest

from cep.agents.planner import PotentialField
from cep.agents.policies import PlannerPolicy
from cep.runs.episodes import Episode, read_episodes, run_episodes, seed_bank
from cep.runs.records import write_rows

KW = {"n_pursuers": 10, "t_max": 100}


class Recording:
    """Wraps a policy; records each episode's start state, seen at its first step."""

    def __init__(self, policy, log):
        self.policy, self.log, self.label = policy, log, "recording"

    def act(self, obs, envs):
        for env in envs:
            if env.t == 0:
                self.log.append((env.np_random_seed, env.evader_position.copy(), env.pursuer_positions.copy(),
                                 env.patrol_speeds.copy()))
        return self.policy.act(obs, envs)


class StandStill:
    label = "still"

    def act(self, obs, envs):
        return np.zeros((len(envs), 2), np.float32), None


class PlannerEveryOtherStep:
    """Says the planner chose the action on even steps: the runner counts what a policy reports."""

    label = "alternating"

    def act(self, obs, envs):
        return np.zeros((len(envs), 2), np.float32), np.array([env.t % 2 == 0 for env in envs])


def test_the_seed_bank_pairs_start_states_across_policies():
    seeds = seed_bank(11, 5)
    assert seeds == [11, 12, 13, 14, 15]
    starts_pfm, starts_still = [], []
    pfm = run_episodes(KW, Recording(PlannerPolicy(PotentialField()), starts_pfm), seeds, batch=2)
    still = run_episodes(KW, Recording(StandStill(), starts_still), seeds, batch=3)
    assert [e.seed for e in pfm] == seeds and [e.seed for e in still] == seeds
    by_seed = lambda log: {s: rest for s, *rest in log}  # noqa: E731
    a, b = by_seed(starts_pfm), by_seed(starts_still)
    assert sorted(a) == seeds == sorted(b)
    for s in seeds:
        for x, y in zip(a[s], b[s]):
            assert np.array_equal(x, y)
    assert not any(e.escaped for e in still)  # standing still never escapes
    assert all(e.escaped for e in pfm)  # the planner does, from these starts


def test_batching_does_not_change_results():
    seeds = list(range(20, 26))
    one = run_episodes(KW, PlannerPolicy(PotentialField()), seeds, batch=1)
    many = run_episodes(KW, PlannerPolicy(PotentialField()), seeds, batch=4)
    assert one == many


def test_observe_sees_the_reset_and_every_step_and_the_planner_steps_are_counted():
    seen = []
    episodes = run_episodes({"n_pursuers": 0, "t_max": 7, "observation": "state"}, PlannerEveryOtherStep(), [3, 4],
                            batch=2,
                            observe=lambda k, env, obs: seen.append((k, env.t, float(obs[0]))))
    assert [e.steps for e in episodes] == [7, 7] and all(e.timed_out for e in episodes)
    assert sorted(t for k, t, _ in seen if k == 0) == list(range(8))  # t = 0 after the reset, then 1..7
    assert [e.planner_steps for e in episodes] == [4, 4]  # steps taken at t = 0, 2, 4, 6
    assert episodes[0].takeover_rate == pytest.approx(4 / 7)
    # the observation seen is the state: t_f = (1 - t / t_max) / 2 scales every ray, 0 at the time-out
    first = [o for k, t, o in seen if k == 0]
    assert first[0] > first[-2] > first[-1] == 0.0


def test_an_episode_record_and_its_csv_round_trip(tmp_path):
    e = Episode(seed=5, steps=80, escaped=True, captured=False, timed_out=False, total_reward=-8.0)
    assert e.reward_per_step == -0.1 and e.takeover_rate is None
    write_rows([vars(e), vars(Episode(6, 40, False, True, False, -2.0))], tmp_path / "episodes.csv")
    assert read_episodes(tmp_path / "episodes.csv") == [e, Episode(6, 40, False, True, False, -2.0)]
