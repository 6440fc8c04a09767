"""A non-editable install works: the wheel carries the Hydra configs (cep/conf) and the commands run from anywhere."""

import json
import site
import subprocess
import sys
import sysconfig
import zipfile
from importlib.metadata import version
from pathlib import Path

import pytest

from cep.runs.groups import CONF_DIR


def test_the_commands_and_the_tests_compose_from_the_packaged_configs(compose_raw):
    import cep.conf

    assert CONF_DIR == Path(cep.conf.__file__).resolve().parent
    assert (CONF_DIR / "train.yaml").is_file() and (CONF_DIR / "hydra" / "help" / "cep_train.yaml").is_file()
    cfg = compose_raw(hydra=True)
    assert ("pkg", "cep.conf") in [(s.schema, s.path) for s in cfg.hydra.runtime.config_sources]


@pytest.mark.slow
def test_a_wheel_installed_in_a_fresh_venv_runs_a_smoke_training_from_an_unrelated_folder(tmp_path, root):
    """The wheel's own cep and cep.conf, not the checkout's: the fresh venv holds the wheel (installed without
    dependencies) and sees this venv's dependencies through a .pth line, which runs none of this venv's .pth
    files (so the editable install's finder stays off)."""
    dist = tmp_path / "dist"
    isolation = [] if int(version("setuptools").split(".")[0]) < 68 else ["--no-build-isolation"]
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", *isolation, "-q", "-w", str(dist),
                            str(root)], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stderr[-3000:]
    wheel, = dist.glob("cep-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for name in ("cep/conf/__init__.py", "cep/conf/train.yaml", "cep/conf/evaluate.yaml", "cep/conf/arena/circle.yaml",
                 "cep/conf/debug/smoke.yaml", "cep/conf/hydra/help/cep_train.yaml", "cep/reference/table1_paper.csv"):
        assert name in names, name

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    fresh_site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                     capture_output=True, text=True, check=True).stdout.strip())
    ours = [p for p in {sysconfig.get_paths()["purelib"], *site.getsitepackages()} if Path(p).is_dir()]
    (fresh_site / "zz_dependencies.pth").write_text("\n".join(ours) + "\n")
    install = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q", "--target",
                              str(fresh_site), str(wheel)], capture_output=True, text=True, timeout=300)
    assert install.returncode == 0, install.stderr[-3000:]

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = subprocess.run([str(python), "-c", "import cep, cep.conf, cep.runs.groups as c, sys; "
                            "print(cep.__file__); print(c.CONF_DIR); "
                            "print(any('editable' in type(f).__name__.lower() or 'editable' in str(f).lower() "
                            "for f in sys.meta_path))"],
                           cwd=elsewhere, capture_output=True, text=True, timeout=120)
    assert where.returncode == 0, where.stderr[-3000:]
    module, conf, editable = where.stdout.split()
    assert Path(module).is_relative_to(fresh_site) and Path(conf) == fresh_site / "cep" / "conf"
    assert editable == "False"

    run = tmp_path / "run"
    proc = subprocess.run([str(python), "-m", "cep.train", "debug=smoke", f"hydra.run.dir={run}"], cwd=elsewhere,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads((run / "metrics.json").read_text())["train"]["episodes"] == 3
    hydra = (run / ".hydra" / "hydra.yaml").read_text()
    assert "path: cep.conf" in hydra and "schema: pkg" in hydra
    assert str(root) not in hydra and list(elsewhere.iterdir()) == []
