"""Snapshots: an episode's state restored plays on exactly as the original, bit for bit; the oracle planner."""

import numpy as np
import pytest

from cep.agents.planner import AnchoredOracle, Oracle, PotentialField
from cep.sim.env import ConfinementEscapeEnv
from cep.sim.pursuit import Commanded, Converge, Guard, Intercept, Mixture, PaperPursuit
from cep.sim.snapshot import Snapshot

STRATEGIES = [PaperPursuit, Intercept, Guard, Converge, Mixture]


def play(env, actions, externals=None):
    """Every step's (observation bytes, reward, terminated, truncated, info) until the episode ends."""
    out = []
    for k, action in enumerate(actions):
        if externals is not None:
            env.pursuit.external[:] = externals[k]
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs.tobytes(), reward, terminated, truncated, sorted(info.items())))
        if terminated or truncated:
            break
    return out


def pfm_until_the_end(env, seed):
    """PFM's actions of one episode, played from its reset: they bring pursuers near (captures) in the hard cells."""
    env.reset(seed=seed)
    planner, actions, done = PotentialField(), [], False
    while not done:
        actions.append(planner.action(env.sensed))
        done = any(env.step(actions[-1])[2:4])
    return np.array(actions), env.unwrapped.pursuer_positions.copy()


@pytest.mark.parametrize("strategy", STRATEGIES, ids=lambda s: s.__name__)
@pytest.mark.parametrize("arena", ["rect200", "l_shape", "star"])
def test_a_restored_episode_plays_on_exactly_as_the_original(strategy, arena):
    env = ConfinementEscapeEnv(arena=arena, n_pursuers=40, pursuit=strategy(), evader_max_speed=10.0,
                               evader_sensing_radius=10.0, observation="motion")
    other = env.spawn()
    for seed in range(2):
        actions, _ = pfm_until_the_end(env, seed)
        # from the start, the middle and the last steps before the end (a capture, where there is one, is near)
        for t in sorted({0, len(actions) // 2, max(len(actions) - 3, 0), len(actions) - 1}):
            env.reset(seed=seed)
            before = play(env, actions[:t])
            snapshot = env.snapshot()
            assert snapshot.t == t
            rest = play(env, actions[t:])
            obs, info = other.restore(snapshot)
            if t:
                assert obs.tobytes() == before[-1][0] and sorted(info.items()) == before[-1][4]
            assert play(other, actions[t:]) == rest
            obs_again, _ = env.restore(snapshot)  # the env that played on, back to its own past
            assert obs_again.tobytes() == obs.tobytes() and play(env, actions[t:]) == rest


def test_the_pursuers_commanded_from_outside_are_part_of_the_snapshot():
    env = ConfinementEscapeEnv(n_pursuers=10, pursuit=Commanded(controlled=(0, 3, 7)))
    env.reset(seed=4)
    externals = np.random.default_rng(0).uniform(-10, 10, (300, 10, 2))
    actions = np.tile([[0.3, 0.1]], (300, 1))
    play(env, actions[:15], externals[:15])
    snapshot = env.snapshot()
    assert snapshot.external.shape == (15, 10, 2)
    rest = play(env, actions[15:], externals[15:])
    other = env.spawn()
    other.restore(snapshot)
    assert play(other, actions[15:], externals[15:]) == rest


def test_a_restore_continues_its_own_history_without_playing_it_again(monkeypatch):
    env = ConfinementEscapeEnv(n_pursuers=30)
    actions, _ = pfm_until_the_end(env, 2)
    env.reset(seed=2)
    play(env, actions[:10])
    early = env.snapshot()
    play(env, actions[10:30])
    late = env.snapshot()
    rest = play(env, actions[30:])
    other = env.spawn()
    other.restore(early)
    starts = []
    real_start = ConfinementEscapeEnv._start
    monkeypatch.setattr(ConfinementEscapeEnv, "_start", lambda self, o: starts.append(1) or real_start(self, o))
    other.restore(late)  # continues: plays steps 10-29 only
    assert starts == [] and play(other, actions[30:]) == rest
    other.restore(early)  # it left that history: played again from the reset
    assert starts == [1]


def test_snapshots_refuse_what_they_cannot_replay():
    env = ConfinementEscapeEnv(n_pursuers=30)
    with pytest.raises(RuntimeError, match="call reset"):
        env.snapshot()
    env.reset(seed=1)
    env.step(np.array((0.5, 0.5)))
    snapshot = env.snapshot()
    with pytest.raises(RuntimeError, match="another configuration"):
        ConfinementEscapeEnv(n_pursuers=31).restore(snapshot)
    with pytest.raises(TypeError, match="takes a Snapshot"):
        env.restore({"t": 1})
    assert isinstance(snapshot, Snapshot) and snapshot.actions.dtype == np.float64


def test_a_snapshot_does_not_change_the_episode():
    """Taking snapshots and restoring them in another env leaves the original's episode as it was without."""
    actions, _ = pfm_until_the_end(ConfinementEscapeEnv(n_pursuers=50), 7)
    plain, watched = ConfinementEscapeEnv(n_pursuers=50), ConfinementEscapeEnv(n_pursuers=50)
    plain.reset(seed=7)
    watched.reset(seed=7)
    other = watched.spawn()
    expected, seen = play(plain, actions), []
    for action in actions:
        other.restore(watched.snapshot())
        seen += play(watched, [action])
    assert seen == expected


# -- the oracle ------------------------------------------------------------------------------------------------------

def test_the_oracle_takes_the_soonest_escape_where_nothing_is_in_the_way():
    """No pursuer, the evader 50 m below the top wall of rect200 (|x|, |y| <= 100): +y (heading 4 of 16) escapes
    first, after ceil(50 / 1.5) = 34 steps at 15 m/s and dt = 0.1 s (its neighbours at 22.5 degrees after 37).
    Within a step of the wall every upward heading escapes at once: the first of them is kept."""
    env = ConfinementEscapeEnv(n_pursuers=0)
    env.reset(seed=0, options={"evader": [0.0, 50.0]})
    oracle, steps, done = Oracle(headings=16, horizon=40), 0, False
    np.testing.assert_allclose(oracle.plan(env), (0.0, 1.0), atol=1e-7)
    while not done:
        _, _, terminated, truncated, info = env.step(oracle.plan(env))
        steps, done = steps + 1, terminated or truncated
    assert info["is_success"] and steps == 34


def test_the_oracle_leaves_the_episode_it_plans_for_untouched_and_is_deterministic():
    env = ConfinementEscapeEnv(n_pursuers=50, pursuit="intercept", evader_max_speed=10.0)
    env.reset(seed=3)
    for _ in range(5):
        env.step(np.array((0.2, -0.4)))
    before = env.snapshot()
    first = Oracle(headings=8, horizon=10).plan(env)
    assert env.snapshot().fingerprint == before.fingerprint and env.t == 5
    assert np.array_equal(Oracle(headings=8, horizon=10).plan(env), first)


def test_the_oracle_holds_its_choice_between_replans():
    env = ConfinementEscapeEnv(n_pursuers=30)
    env.reset(seed=5)
    oracle = Oracle(headings=8, horizon=10, replan=4)
    chosen = [oracle.plan(env)]
    for _ in range(7):
        env.step(chosen[-1])
        chosen.append(oracle.plan(env))
    assert all(np.array_equal(chosen[k], chosen[0]) for k in range(4))
    assert all(np.array_equal(chosen[k], chosen[4]) for k in range(4, 8))


def test_the_oracle_has_no_action_from_what_the_evader_senses():
    env = ConfinementEscapeEnv(n_pursuers=5)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="plays alone"):
        Oracle().action(env.sensed)
    with pytest.raises(ValueError, match="replan"):
        Oracle(horizon=5, replan=6)


def test_the_oracle_plays_alone_from_the_config_and_is_refused_as_a_scaffold(compose):
    from cep.runs.config import ConfigError

    cfg = compose("agent=planner", "planner=oracle", "planner.headings=8", entry="evaluate")
    oracle = cfg.build_planner()
    assert isinstance(oracle, Oracle) and oracle.budget == 8 * 20
    for agent in ("sr2l", "iac"):
        with pytest.raises(ConfigError, match="planner=.*(true simulator|IAC has no planner)"):
            compose(f"agent={agent}", "planner=oracle")


# -- the anchored oracle: a trained actor's correction -------------------------------------------------------------

def constant(action):
    """An actor that always takes ``action`` (as ``actions(obs_batch)``)."""
    return lambda obs: np.tile(np.asarray(action, dtype=np.float32), (len(obs), 1))


def rollout(env, snapshot, first, actor, oracle):
    """An independent replay of one of the anchored oracle's rollouts: ``first`` held ``hold`` steps (None: the actor
    from the start), then the actor, to the horizon; True where it ends in a capture."""
    scratch = env.spawn()
    obs, _ = scratch.restore(snapshot)
    for k in range(1, oracle.horizon + 1):
        action = first if first is not None and k <= oracle.hold else actor(obs[None])[0]
        obs, _, terminated, truncated, info = scratch.step(action)
        if terminated or truncated:
            return bool(info["captured"])
    return False


def test_the_anchored_oracle_keeps_the_actors_action_where_nothing_catches_it():
    """No pursuer, the evader 50 m below the top wall heading up: its own rollout escapes, so the label is its own
    action, bit for bit, at every step, and nothing is corrected."""
    env = ConfinementEscapeEnv(n_pursuers=0)
    obs, _ = env.reset(seed=0, options={"evader": [0.0, 50.0]})
    actor = constant((0.1, 0.7))
    teacher, done = AnchoredOracle(headings=8, horizon=40).policy(actor), False
    while not done:
        label, corrected = teacher.act(obs[None], [env])
        np.testing.assert_array_equal(label, actor(obs[None]))
        assert not corrected.any()
        obs, _, terminated, truncated, _ = env.step(label[0])
        done = terminated or truncated
    assert teacher.steps == env.t and teacher.corrected == 0


def test_the_anchored_oracle_corrects_only_an_actor_about_to_be_caught_and_with_a_heading_that_is_not():
    """50 intercepting pursuers and an actor that always runs +x: where the actor's own rollout is caught and a held
    heading's is not (each checked by an independent replay), the label is that heading; elsewhere the actor's own
    action. Two envs in one batch; the episodes planned for are left untouched and the labels are deterministic."""
    oracle, actor = AnchoredOracle(headings=8, horizon=15, hold=5), constant((1.0, 0.0))
    envs = [ConfinementEscapeEnv(n_pursuers=50, pursuit="intercept", evader_max_speed=10.0) for _ in range(2)]
    obs = np.stack([env.reset(seed=s)[0] for env, s in zip(envs, (3, 4))])
    teacher, again = oracle.policy(actor), oracle.policy(actor)
    directions = [(np.cos(a), np.sin(a)) for a in 2 * np.pi * np.arange(8) / 8]
    seen = {True: 0, False: 0}
    for _ in range(30):
        if any(env._done for env in envs):
            break
        before = [env.snapshot() for env in envs]
        labels, corrected = teacher.act(obs, envs)
        np.testing.assert_array_equal(again.act(obs, envs)[0], labels)
        for i, env in enumerate(envs):
            assert env.snapshot().fingerprint == before[i].fingerprint
            caught = rollout(env, before[i], None, actor, oracle)
            seen[bool(corrected[i])] += 1
            if corrected[i]:
                assert caught and not rollout(env, before[i], labels[i], actor, oracle)
                assert any(np.allclose(labels[i], d, atol=1e-6) for d in directions)
            else:
                np.testing.assert_array_equal(labels[i], actor(obs[i:i + 1])[0])
                if caught:  # kept although caught: no heading escapes the capture either
                    assert all(rollout(env, before[i], np.array(d, dtype=np.float32), actor, oracle)
                               for d in directions)
        obs = np.stack([env.step(labels[i])[0] for i, env in enumerate(envs)])
    assert seen[True] > 0 and seen[False] > 0  # both kinds of state were met
    assert (teacher.corrected, teacher.steps) == (seen[True], seen[True] + seen[False])


def test_the_anchored_oracle_is_a_distillations_teacher_only(compose, smoke):
    from cep.runs.config import ConfigError

    cfg = smoke("train.distil_teacher=oracle_anchored", "train.distil_rounds=1")
    assert cfg.train.teacher_planner() == AnchoredOracle(headings=8, horizon=20, hold=5)
    for agent in ("planner", "sr2l"):
        with pytest.raises(ConfigError, match="planner=.*AnchoredOracle.*a distillation's teacher only"):
            compose(f"agent={agent}", "planner=oracle_anchored")
    with pytest.raises(ValueError, match="a distillation's teacher only"):
        AnchoredOracle().action(None)
    with pytest.raises(ValueError, match="hold=30"):
        AnchoredOracle(horizon=20, hold=30)


class Remembering:
    """A user's strategy with a memory: it turns every pursuer a little more each step it has played."""

    name = "remembering"

    def start(self, arena, n_pursuers):
        self.steps = 0

    def commands(self, situation):
        self.steps += 1
        angle = 0.1 * self.steps + np.arange(len(situation.positions))
        return 5.0 * np.column_stack([np.cos(angle), np.sin(angle)]), np.zeros(len(angle), dtype=bool)


def test_a_strategy_with_a_memory_is_asked_again_and_a_memoryless_one_replays_its_commands(monkeypatch):
    env = ConfinementEscapeEnv(n_pursuers=20, pursuit=Remembering())
    env.reset(seed=1)
    actions = np.tile([[0.1, -0.2]], (40, 1))
    play(env, actions[:25])
    snapshot = env.snapshot()
    rest = play(env, actions[25:])
    other = env.spawn()
    other.restore(snapshot)
    assert other.pursuit.steps == 25 and play(other, actions[25:]) == rest

    asked = []
    real = Intercept.commands
    monkeypatch.setattr(Intercept, "commands", lambda self, s: asked.append(s.t) or real(self, s))
    env = ConfinementEscapeEnv(n_pursuers=20, pursuit="intercept")
    env.reset(seed=1)
    play(env, actions[:25])
    snapshot, asked[:] = env.snapshot(), []
    env.spawn().restore(snapshot)
    assert asked == [24]  # the last step only, played in full
