"""docs/planners.md's planner of one's own, run exactly as written there: its module and config file from the page,
its commands from the page (with a short training budget), from a folder outside cep."""

import json
import os
import re
import shlex
import subprocess
import sys

import pytest

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]
#: the training budget the test adds to the page's training command
SHORT = ["debug=smoke"]


def page_examples() -> dict[str, str]:
    """name -> the code block after each ``<!-- example: name -->`` marker of docs/planners.md."""
    text = (ROOT / "docs" / "planners.md").read_text()
    return {m.group(1): m.group(2) for m in re.finditer(r"<!-- example: (\S+) -->\n```\w*\n(.*?)```", text, re.S)}


def commands(block: str) -> list[list[str]]:
    """The page's shell commands, continuation lines joined and comments dropped, ``$PWD`` left to the shell."""
    joined = re.sub(r"\\\n\s*", " ", block)
    return [line.split("#")[0].strip() for line in joined.splitlines() if line.strip() and "#" != line.strip()[0]]


def test_the_page_holds_the_module_the_config_and_the_commands():
    examples = page_examples()
    assert set(examples) == {"my_planners.py", "my_conf/planner/widest_gap.yaml", "commands"}
    assert 25 <= len(examples["my_planners.py"].splitlines()) <= 40  # the ~30 lines the page promises
    assert [c.split()[2] if c.startswith("python") else c.split()[0] for c in commands(examples["commands"])] == [
        "export", "cep.train", "cep.evaluate", "cep.evaluate", "cep.rollout", "cep.rollout"]


@pytest.mark.slow
def test_a_planner_of_ones_own_module_trains_sr2l_and_is_evaluated_without_editing_cep(tmp_path):
    examples = page_examples()
    for name in ("my_planners.py", "my_conf/planner/widest_gap.yaml"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(examples[name])
    lines = commands(examples["commands"])
    script = "set -e\n" + "\n".join(line + (" " + " ".join(SHORT) if " cep.train " in f" {line} " else "")
                                     for line in lines)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PATH"] = f"{os.path.dirname(sys.executable)}:{env['PATH']}"
    done = subprocess.run(["bash", "-c", script.replace("python ", shlex.quote(sys.executable) + " ")], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert list((tmp_path / "runs" / "gap_alone_gif").glob("*.gif"))  # cep.rollout played the user's planner
    trained = json.loads((tmp_path / "runs" / "gap" / "metrics.json").read_text())
    assert trained["policy"] == "sr2l" and trained["train"]["episodes"] == 3
    from cep.runs.run_files import load_run_config

    sys.path.insert(0, str(tmp_path))
    try:
        assert load_run_config(tmp_path / "runs" / "gap").planner["_target_"] == "my_planners.WidestGap"
    finally:
        sys.path.remove(str(tmp_path))
    deployed = json.loads((tmp_path / "runs" / "gap_eval" / "evaluation.json").read_text())
    alone = json.loads((tmp_path / "runs" / "gap_alone" / "evaluation.json").read_text())
    assert deployed["metrics"]["mean_takeover_rate"] > 0 and alone["policy"] == "widest_gap"
    assert (tmp_path / "runs" / "gap_gif" / "episode.gif").stat().st_size > 1000


class Refusing:
    """A user's plug-in whose constructor raises, by an argument or not."""

    def __init__(self, path: str = "here", level: int = 1):
        if level > 1:
            raise FileNotFoundError(f"path={path} does not exist")
        raise RuntimeError("the license server is down")


def test_a_plug_in_constructor_that_raises_is_refused_in_one_line_by_its_key():
    from cep.sim import plugins
    from cep.sim.checks import ParameterError

    target = f"{__name__}.Refusing"
    with pytest.raises(ParameterError, match=r"^planner.path='/no': .*Refusing refused it: FileNotFoundError: "
                                             r"path=/no does not exist$"):
        plugins.build({"_target_": target, "path": "/no", "level": 2}, "planner")
    with pytest.raises(ParameterError, match=r"^planner._target_=.*Refusing refused it: RuntimeError: the licen"):
        plugins.build({"_target_": target}, "planner")


@pytest.mark.slow
def test_a_shipped_plug_in_that_refuses_its_value_ends_the_command_in_one_line():
    done = subprocess.run([sys.executable, "-m", "cep.evaluate", "agent=planner", "pursuit=learned",
                           "pursuit.model=/nonexistent"], capture_output=True, text=True)
    assert done.returncode != 0 and "Traceback" not in done.stderr + done.stdout
    assert (done.stderr + done.stdout).strip().splitlines()[-1].startswith(
        "cep: config error: pursuit.model='/nonexistent': cep.agents.learned_pursuit.LearnedPursuit refused it")
