"""The headline's trained models, committed under results/paper/models/ by scripts/reproduce.py, replayed: each plays
the default cell's test-bank episodes it played for Table 1, episode for episode (outcome, length, reward and the
planner's take-overs, exactly), and their escape rate is results/paper/table1.csv's. A change to the simulator, the
policies or the scaffold that moves any trained episode fails here.

numba compiles for the host CPU, so another CPU may round differently and fail here without any change to cep."""

import json
from pathlib import Path

import pytest

from cep.agents.policies import load_policy
from cep.analysis.report import read_table1
from cep.runs.episodes import read_episodes, run_episodes, seed_bank

MODELS = Path(__file__).resolve().parents[1] / "results" / "paper" / "models"
RECORD = json.loads((MODELS / "models.json").read_text()) if (MODELS / "models.json").is_file() else {}


def test_the_headline_s_models_are_committed():
    assert set(RECORD) == {"sr2l", "sr2l_actor", "actor_alone", "iac_1000", "iac"}
    for entry in RECORD.values():
        assert (MODELS / entry["model"] / "model.zip").is_file() and (MODELS / entry["model"] / "config.yaml").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("policy", sorted(RECORD))
def test_a_committed_model_replays_its_table1_episodes(policy):
    import torch

    entry = RECORD[policy]
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        played = run_episodes(entry["env"], load_policy(MODELS / entry["model"], entry["mode"]),
                              seed_bank(entry["first_seed"], entry["episodes"]))
    finally:
        torch.set_num_threads(threads)
    assert played == read_episodes(MODELS / entry["episodes_file"])
    cell = tuple(entry["cell"][k] for k in ("speed_ratio", "sensing_ratio", "pursuers"))
    row, = [r for r in read_table1(MODELS.parent / "table1.csv") if r["agent"] == policy and r["seed"] == entry["seed"]
            and (r["speed_ratio"], r["sensing_ratio"], r["pursuers"]) == cell]
    assert row["escape_pct"] == entry["escape_pct"] == round(100 * sum(e.escaped for e in played) / len(played), 1)
