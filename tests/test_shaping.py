import gymnasium as gym
import numpy as np
import pytest

import cep
from cep.runs.paper import paper_table1
from cep.runs.shaping import CapturePenalty, CellMixture, capture_penalty_function, horizon_penalty


def test_the_horizon_penalty_by_hand():
    # t_max = 3, dt = 0.1, Ve = 15: from t = 1, the steps k = 2, 3 with t_f(2) = 1/6, t_f(3) = 0
    assert horizon_penalty(1, 0.5, 3, 15.0, 0.1) == pytest.approx((1 / 6) * 1.5)
    assert horizon_penalty(0, 0.5, 3, 15.0, 0.1) == pytest.approx((1 / 3 + 0.5 * 1 / 6) * 1.5)
    assert horizon_penalty(3, 0.99, 3, 15.0, 0.1) == 0.0  # nothing left to come at the time-out
    p = capture_penalty_function("horizon", 0.95, 300, 15.0, 0.1)
    assert p(10) == pytest.approx(horizon_penalty(10, 0.95, 300, 15.0, 0.1)) and p(10) > p(200) > 0
    assert capture_penalty_function("0", 0.95, 300, 15.0, 0.1) is None
    assert capture_penalty_function("20", 0.95, 300, 15.0, 0.1)(7) == 20.0


def test_a_capture_in_training_costs_the_penalty(still_pursuer):
    env = CapturePenalty(gym.make(cep.ENV_ID, n_pursuers=0), lambda t: 100.0 + t)
    env.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(0.5, 0.0)]})
    plain = gym.make(cep.ENV_ID, n_pursuers=0)
    plain.reset(seed=0, options={"evader": [0.0, 0.0], "pursuers": [still_pursuer(0.5, 0.0)]})
    _, r, terminated, _, info = env.step(np.zeros(2, np.float32))
    _, r_plain, *_ = plain.step(np.zeros(2, np.float32))
    assert terminated and info["captured"] and r == pytest.approx(r_plain - 101.0)


def test_the_cell_mixture_draws_table_cells_and_unwraps_to_the_current_one():
    cells = [{"n_pursuers": m, "pursuer_max_speed": v} for m, v in ((5, 10.0), (7, 15.0), (9, 7.5))]
    env = CellMixture(cells)
    env.reset(seed=3)
    seen = set()
    for _ in range(30):
        env.reset()
        assert env.unwrapped is env.cells[env.cell_index].unwrapped
        assert env.unwrapped.n_pursuers == cells[env.cell_index]["n_pursuers"]
        seen.add(env.cell_index)
    assert seen == {0, 1, 2}


def test_the_same_seed_draws_the_same_cells_and_starts():
    cells = [{"n_pursuers": m} for m in (5, 7, 9)]

    def draws(seed):
        env = CellMixture(cells)
        out = [(env.cell_index, env.reset(seed=seed)[0].tobytes())]
        for _ in range(8):
            obs, _ = env.reset()
            out.append((env.cell_index, obs.tobytes()))
        return out
    assert draws(4) == draws(4) and draws(4) != draws(5)


def test_the_grid_has_the_papers_25_cells():
    assert len(paper_table1()) == 25 and (1.0, 1.0, 50) in paper_table1()
