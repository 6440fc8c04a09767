"""scripts/compare_episodes.py: its digests are deterministic, see a change of the physics, and a checkout compared
with itself differs in no case."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import compare_episodes  # noqa: E402

from cep.sim import world  # noqa: E402


def test_a_case_digests_the_same_twice_with_seeded_and_unseeded_resets():
    case = compare_episodes.cases()[-1]  # pursuers placed against the walls by a reset option
    first = compare_episodes.digest(case, 4)  # the fourth reset is unseeded: it goes on from the third's generator
    assert first == compare_episodes.digest(case, 4) and first["steps"] > 0


def test_the_digest_sees_a_change_of_the_physics(monkeypatch):
    case = {"env": {"n_pursuers": 30}, "policy": "planner"}
    before = compare_episodes.digest(case, 3)
    monkeypatch.setattr(world, "TRAVEL_PER_SUBSTEP", 0.25)  # twice the substeps: the same motion, other roundings
    assert compare_episodes.digest(case, 3)["sha256"] != before["sha256"]


@pytest.mark.slow
def test_a_checkout_compared_with_itself_differs_in_no_case():
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "compare_episodes.py"), "--baseline", str(ROOT),
                          "--episodes", "1"], capture_output=True, text=True, check=True)
    report = json.loads(out.stdout)
    assert report["cases"] == len(compare_episodes.cases()) and report["cases_differing"] == 0
    assert report["this"] == report["baseline"] and report["steps"] > 0
