import json

import pytest

from cep.runs.rollout import main, play
from cep.agents.planner import PotentialField
from cep.agents.policies import PlannerPolicy


def test_play_returns_the_outcome_and_one_frame_per_step_plus_the_start():
    outcome, frames = play({"n_pursuers": 0}, PlannerPolicy(PotentialField()), seed=0)
    assert outcome["escaped"] and not outcome["captured"] and outcome["takeover_rate"] is None
    assert len(frames) == outcome["steps"] + 1 and frames[0].shape == (480, 480, 3)


def test_the_command_writes_a_gif_a_png_and_the_outcome(tmp_path, capsys):
    outcome = main(["--seed", "2", "--pursuers", "5", "--out", str(tmp_path), "--fps", "20"])
    for name in ("episode.gif", "last_frame.png", "outcome.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert json.loads((tmp_path / "outcome.json").read_text()) == outcome
    assert json.loads(capsys.readouterr().out)["gif"] == str(tmp_path / "episode.gif")


@pytest.mark.parametrize("argv, message", [
    (["--fps", "0"], "--fps: must be an integer >= 1, got 0"),
    (["--seed", "-1"], "--seed: must be an integer in [0, 4294967295], got -1"),
    (["--pursuers", "many"], "--pursuers: must be an integer >= 0"),
    (["--env", "dt"], "--env: expects KEY=VALUE"),
    (["--model", "nowhere"], "neither a run folder holding model.zip nor a model .zip file"),
    (["--env", "dt=-1"], "environment: dt=-1: must be a finite number > 0"),
    (["--env", "colour=1"], "environment:"),
])
def test_bad_arguments_are_one_line_and_exit_2(argv, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        main(argv + ["--out", str(tmp_path)])
    assert err.value.code == 2
    assert message in capsys.readouterr().err


@pytest.fixture(scope="module")
def untrained_run(tmp_path_factory, smoke, run_folder):
    """A run folder (config.yaml + an untrained SR2L model.zip): enough for the command to load and play it."""
    return run_folder(smoke("env.t_max=30"), tmp_path_factory.mktemp("rollout") / "run")


@pytest.mark.parametrize("which", ["folder", "zip"])
def test_a_run_folder_or_its_zip_is_played(untrained_run, which, tmp_path):
    model = untrained_run if which == "folder" else untrained_run / "model.zip"
    outcome = main(["--model", str(model), "--pursuers", "3", "--out", str(tmp_path)])
    assert outcome["steps"] <= 30 and (tmp_path / "episode.gif").is_file()


def test_a_model_outside_its_run_folder_or_a_damaged_one_is_one_line(untrained_run, tmp_path, capsys):
    import shutil

    loose = tmp_path / "loose.zip"
    shutil.copy(untrained_run / "model.zip", loose)
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    shutil.copy(untrained_run / "config.yaml", damaged / "config.yaml")
    (damaged / "model.zip").write_bytes(b"not a zip")
    for model, message in ((loose, "not a cep run folder"), (damaged, "not a readable SB3 model")):
        with pytest.raises(SystemExit) as err:
            main(["--model", str(model), "--out", str(tmp_path / "out")])
        assert err.value.code == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert message in lines[-1] and "Traceback" not in "\n".join(lines)


class Still:
    """A user's own planner: never moves (so the episode times out or ends in a capture, never escapes)."""

    name = "still"

    def action(self, sensed):
        import numpy as np

        return np.zeros(2, dtype=np.float32)


@pytest.mark.parametrize("how", ["class path", "config file"])
def test_the_planner_played_may_be_one_of_ones_own(how, tmp_path):
    target = f"{__name__}.Still"
    spec = tmp_path / "still.yaml"
    spec.write_text(f"_target_: {target}\n")
    outcome = main(["--planner", target if how == "class path" else str(spec), "--pursuers", "3", "--seed", "1",
                    "--env", "t_max=20", "--out", str(tmp_path / "gif")])
    assert not outcome["escaped"] and outcome["steps"] == 20 and (tmp_path / "gif" / "episode.gif").is_file()
