import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cep import evaluate as evaluate_mod
from cep.config import ConfigError
from cep.evaluate import Episode, evaluate, planner_policy, run_episodes, summarise, wilson_interval
from cep.planner import PotentialField
from test_config import composed, to_config

ROOT = Path(__file__).resolve().parents[1]
KW = {"n_pursuers": 10, "t_max": 100}


def recording(policy, log):
    """Wrap a policy to record each episode's start state, seen at its first step."""
    def act(obs, envs):
        for env in envs:
            inner = env.unwrapped
            if inner.t == 0:
                log.append((inner.np_random_seed, inner._evader_pos.copy(), inner._pursuer_pos.copy(),
                            inner.patrol_speeds.copy()))
        return policy(obs, envs)
    return act


def test_the_seed_bank_pairs_start_states_across_agents():
    seeds = [11, 12, 13, 14, 15]
    starts_pfm, starts_still = [], []
    pfm = run_episodes(KW, recording(planner_policy(PotentialField()), starts_pfm), seeds, batch=2)
    still = run_episodes(KW, recording(lambda obs, envs: np.zeros((len(envs), 2), np.float32), starts_still),
                         seeds, batch=3)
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
    one = run_episodes(KW, planner_policy(PotentialField()), seeds, batch=1)
    many = run_episodes(KW, planner_policy(PotentialField()), seeds, batch=4)
    assert one == many


def test_summary_and_wilson_interval_by_hand():
    episodes = [Episode(0, 80, True, False, False, -8.0), Episode(1, 100, True, False, False, -20.0),
                Episode(2, 30, False, True, False, -9.0), Episode(3, 300, False, False, True, -30.0)]
    s = summarise(episodes)
    assert (s["escape_rate"], s["capture_rate"], s["timeout_rate"]) == (0.5, 0.25, 0.25)
    assert s["mean_escape_steps"] == 90.0
    assert s["mean_reward_per_step"] == pytest.approx(np.mean([-0.1, -0.2, -0.3, -0.1]))
    lo, hi = wilson_interval(8, 10)
    z = 1.959964
    centre = (0.8 + z * z / 20) / (1 + z * z / 10)
    half = z * math.sqrt(0.8 * 0.2 / 10 + z * z / 400) / (1 + z * z / 10)
    assert (lo, hi) == pytest.approx((centre - half, centre + half))
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0) and wilson_interval(0, 10)[0] == pytest.approx(0.0)
    assert wilson_interval(10, 10)[0] == pytest.approx(10 / (10 + z * z))  # p = 1: lower bound n / (n + z^2)


def test_a_finished_cell_is_not_recomputed(tmp_path, monkeypatch):
    cfg = to_config(composed("agent=pfm", "eval.episodes=3", "pursuers=5"))
    first = evaluate(cfg, tmp_path)
    assert first["metrics"]["episodes"] == 3 and (tmp_path / "episodes.csv").is_file()

    def fail(*args, **kwargs):
        raise AssertionError("a finished cell was recomputed")

    monkeypatch.setattr(evaluate_mod, "run_episodes", fail)
    again = evaluate(cfg, tmp_path)
    assert again == json.loads((tmp_path / "evaluation.json").read_text()) == json.loads(json.dumps(first))


def test_evaluate_a_trained_run_and_refuse_a_mislabelled_one(tmp_path):
    from cep.train import train

    train(to_config(composed("debug=smoke")), tmp_path / "run")
    result = evaluate(to_config(composed("agent=sr2l", f"model={tmp_path / 'run'}", "eval.episodes=4",
                                         "pursuers=50", "ratios=v1_r1")), tmp_path / "eval")
    assert result["agent"] == "sr2l" and result["cell"]["pursuers"] == 50
    assert result["env"]["pursuer_max_speed"] == 15.0 and result["env"]["evader_sensing_radius"] == 10.0
    with pytest.raises(ConfigError, match="trained as agent=sr2l"):
        evaluate(to_config(composed("agent=iac", f"model={tmp_path / 'run'}")), tmp_path / "eval2")
    with pytest.raises(ConfigError, match="needs model="):
        evaluate(to_config(composed("agent=iac")), tmp_path / "eval3")
    with pytest.raises(ConfigError, match="no model.zip"):
        evaluate(to_config(composed("agent=iac", f"model={tmp_path / 'nothing'}")), tmp_path / "eval4")


def test_multirun_of_two_cells_on_the_cluster_launcher_and_its_resubmission(tmp_path):
    cmd = [sys.executable, "-m", "cep.evaluate", "-m", "experiment=table1", "agent=pfm",
           "hydra/launcher=local_cluster", "pursuers=10", "ratios=v1_r1,v2_r2", "eval.episodes=4",
           f"hydra.sweep.dir={tmp_path}"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    cells = sorted(p.parent.name for p in tmp_path.glob("*/evaluation.json"))
    assert cells == ["V1.0_R1.0_m10", "V2.0_R2.0_m10"]
    env = json.loads((tmp_path / "V2.0_R2.0_m10" / "evaluation.json").read_text())["env"]
    assert env["pursuer_max_speed"] == 7.5 and env["evader_sensing_radius"] == 20.0
    stamp = (tmp_path / "V1.0_R1.0_m10" / "evaluation.json").stat().st_mtime_ns
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0
    assert (tmp_path / "V1.0_R1.0_m10" / "evaluation.json").stat().st_mtime_ns == stamp  # skipped, not redone


def test_a_run_is_evaluated_with_its_own_observation_model(tmp_path):
    from cep.train import train

    train(to_config(composed("debug=smoke", "env.n_rays=36", "env.ray_frame=heading")), tmp_path / "run")
    result = evaluate(to_config(composed(f"model={tmp_path / 'run'}", "eval.episodes=3", "pursuers=10")),
                      tmp_path / "eval")
    assert result["env"]["n_rays"] == 36 and result["env"]["ray_frame"] == "heading"
    assert result["env"]["n_pursuers"] == 10 and result["metrics"]["episodes"] == 3


def test_a_start_region_without_room_for_pursuers_fails_at_start_up(tmp_path):
    with pytest.raises(ConfigError, match="no room for pursuers"):
        evaluate(to_config(composed("agent=pfm", "env.start_size=199")), tmp_path)
