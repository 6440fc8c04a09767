import numpy as np

from cep.runs.callbacks import EpisodeLogger
from cep.runs.train import build_model, make_vec_env


def test_the_logger_records_each_episode_and_stops_at_the_budget(tmp_path, smoke):
    cfg = smoke("train.episodes=2", "env.t_max=20")
    model = build_model(cfg, make_vec_env(cfg, cfg.env_kwargs()), tmp_path)
    rows, evals, saved = [], [], []
    logger = EpisodeLogger(cfg, tmp_path, rows, evals, cfg.env_kwargs(), 0.0, checkpoint=saved.append)
    model.learn(total_timesteps=10_000, callback=logger)
    assert [r["episode"] for r in rows] == [1, 2]
    assert rows[-1]["num_timesteps"] == model.num_timesteps == sum(r["steps"] for r in rows)
    assert all(r["steps"] <= 20 for r in rows) and "takeover_rate" in rows[0]
    assert np.isclose(rows[0]["reward_per_step"], rows[0]["reward"] / rows[0]["steps"])
    assert model.replay_buffer.pos == model.num_timesteps  # the budget's last transition is stored too
    assert saved == [] and evals == []  # checkpoint_every=2 and the budget is 2: only the final one, by train
