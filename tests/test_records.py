import json
import subprocess

import pytest

from cep.runs.records import code_version, read_rows, save_model, write_json, write_rows


def test_rows_round_trip_with_their_types(tmp_path):
    rows = [{"episode": 1, "reward": -1.5, "escaped": True, "label": "a", "note": None},
            {"episode": 2, "reward": 0.25, "escaped": False, "label": "b", "note": None}]
    write_rows(rows, tmp_path / "r.csv", first_fields=["label"])
    assert (tmp_path / "r.csv").read_text().splitlines()[0] == "label,episode,reward,escaped,note"
    back = read_rows(tmp_path / "r.csv")
    assert back == [{k: v for k, v in r.items() if v is not None} for r in rows]  # empty cells are dropped
    assert isinstance(back[0]["episode"], int) and isinstance(back[1]["reward"], float)


def test_no_rows_write_no_file(tmp_path):
    write_rows([], tmp_path / "none.csv")
    assert not (tmp_path / "none.csv").exists()


def test_json_is_written_whole_and_leaves_no_temporary(tmp_path):
    path = write_json({"a": [1, 2], "b": None}, tmp_path / "x.json")
    assert json.loads(path.read_text()) == {"a": [1, 2], "b": None}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.json"]


class _Model:
    """Stands in for an SB3 model: ``save`` writes its bytes, or half of them and raises (a crash mid-save)."""

    def __init__(self, data: bytes, crash: bool = False):
        self.data, self.crash = data, crash

    def save(self, path):
        with open(path, "wb") as f:
            f.write(self.data[: len(self.data) // 2] if self.crash else self.data)
        if self.crash:
            raise OSError("disk full")


def test_a_model_is_saved_whole_or_the_previous_file_stays(tmp_path):

    path = tmp_path / "model.zip"
    save_model(_Model(b"first model"), path)
    assert path.read_bytes() == b"first model" and sorted(p.name for p in tmp_path.iterdir()) == ["model.zip"]
    with pytest.raises(OSError, match="disk full"):
        save_model(_Model(b"second model", crash=True), path)
    assert path.read_bytes() == b"first model"  # the half-written new one never took its place


@pytest.mark.slow
def test_the_code_version_is_the_commit_and_says_where_its_paths_changed(tmp_path):
    assert code_version(tmp_path) == "unknown"  # not a git checkout
    (tmp_path / "cep").mkdir()
    (tmp_path / "cep" / "a.py").write_text("x = 1\n")
    (tmp_path / "notes.md").write_text("a\n")

    def git(*args):
        return subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                              capture_output=True, text=True).stdout.strip()

    git("init", "-q")
    git("add", "-A")
    git("commit", "-qm", "one")
    head = git("rev-parse", "HEAD")
    assert code_version(tmp_path) == head
    (tmp_path / "notes.md").write_text("b\n")  # outside the paths
    assert code_version(tmp_path, ["cep"]) == head
    (tmp_path / "cep" / "a.py").write_text("x = 2\n")
    assert code_version(tmp_path, ["cep"]) == head + "+changes"
