import numpy as np

from cep.agents.planner import PotentialField
from cep.agents.policies import PlannerPolicy
from cep.analysis.figures import episode_figures, monte_carlo_figure, per_block, record_episode
from cep.runs.episodes import Episode
from cep.sim.observation import state, time_factor


def test_a_recorded_episode_has_its_frames_and_the_snapshot_the_agent_saw():
    recorded = record_episode({"n_pursuers": 20, "observation": "state"}, PlannerPolicy(PotentialField()),
                              seed=1_000_003, snapshot_steps=(0, 10))
    episode = recorded["episode"]
    assert len(recorded["frames"]) == episode.steps + 1
    snap = recorded["snapshots"][10]
    assert snap["t"] == 10 and list(snap["angle_deg"]) == sorted(snap["angle_deg"])
    # the state shown is Eq. (state) of the D_l and D_b shown
    np.testing.assert_allclose(snap["state"], state(snap["D_l"], snap["D_b"], time_factor(10, 300), 1.0, 1.0),
                               atol=1e-6)
    assert np.all(snap["D_l"] <= 1.0) and np.all((0.0 <= snap["D_b"]) & (snap["D_b"] <= 1.0))


def test_episode_figures_write_fig3_fig4_and_the_gif(tmp_path):
    out = episode_figures({"n_pursuers": 5}, PlannerPolicy(PotentialField()), tmp_path, seed=1_000_000,
                          title="PFM", snapshot_step=5)
    assert out["escaped"] and out["steps"] > 5
    for name in ("fig3_escape_sequence.png", "fig4_sensors.png", "escape.gif"):
        assert (tmp_path / name).stat().st_size > 10_000, name


def test_per_block_by_hand():
    episodes = [Episode(k, 100 + k, k % 2 == 0, k % 2 == 1, False, -(100 + k) * 0.1) for k in range(4)]
    times, rewards = per_block(episodes, block=2)
    np.testing.assert_allclose(times, [100.0, 102.0])  # the escaped (even) episode of each block
    np.testing.assert_allclose(rewards, [-0.1, -0.1])


def test_a_monte_carlo_figure_is_written(tmp_path):
    episodes = [Episode(k, 90, True, False, False, -9.0) for k in range(200)]
    path = monte_carlo_figure({"A": episodes, "B": episodes[:100]}, tmp_path / "fig6.png")
    assert path.stat().st_size > 10_000
    times, _ = per_block([Episode(0, 30, False, True, False, -3.0)], block=1)
    assert np.isnan(times[0])  # a block without an escape has no mean escape time
