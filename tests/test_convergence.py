import json

from cep.analysis.convergence import convergence_summary, runs_in
from cep.runs.records import write_rows


def fake_run(folder, rewards, evals, wall):
    folder.mkdir(parents=True)
    write_rows([{"episode": k + 1, "reward_per_step": r} for k, r in enumerate(rewards)], folder / "episodes.csv")
    write_rows([{"episode": e, "escape_rate": rate} for e, rate in evals], folder / "evals.csv")
    (folder / "metrics.json").write_text(json.dumps({"train": {"wall_s": wall}}))


def test_a_summary_of_two_agents_over_seeds(tmp_path):
    step = [-1.0] * 100 + [-0.1] * 300  # converges at episode 150 (see test_report)
    fake_run(tmp_path / "sr2l" / "seed0", step, [(25, 0.5), (50, 0.92), (75, 0.95)], 60.0)
    fake_run(tmp_path / "sr2l" / "seed1", step, [(25, 0.91), (50, 0.93), (75, 0.95)], 61.0)
    fake_run(tmp_path / "iac" / "seed0", [-1.0] * 200 + [-0.1] * 200, [(25, 0.2), (50, 0.5), (75, 0.9)], 30.0)
    summary = convergence_summary(tmp_path, runs_in(tmp_path, ["sr2l", "iac"]), window=50, level=0.9)
    assert summary["sr2l"]["runs"] == ["seed0", "seed1"] and summary["sr2l"]["episodes"] == [400, 400]
    assert summary["sr2l"]["converged_at_episode"] == [150, 150]
    assert summary["sr2l"]["final_actor_escape_rate"] == [0.95, 0.95] and summary["iac"]["wall_s"] == [30.0]
    assert summary["comparison"] == {"level_escape_rate": 0.9,
                                     "first_episode_reaching_level": {"sr2l": [50, 25], "iac": [75]},
                                     "plateau_ratio": {"per_seed": [1.67], "of_means": 1.67, "lowest": 1.67,
                                                       "highest": 1.67, "iac_without_plateau": 0}}
    assert json.loads((tmp_path / "convergence.json").read_text()) == json.loads(json.dumps(summary))
    for name in ("fig5_convergence.png", "fig5_actor_escape_rate.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_the_plateau_ratio_pairs_the_runs_of_a_seed_and_counts_the_runs_without_one():
    from cep.analysis.convergence import plateau_ratio

    found = plateau_ratio([50, 50, 65], [250, 100, None])
    assert found == {"per_seed": [5.0, 2.0, None], "of_means": round(175 / (165 / 3), 2), "lowest": 2.0,
                     "highest": 5.0, "iac_without_plateau": 1}
    assert plateau_ratio([50], [None])["of_means"] is None
