"""The manual as a site: ``mkdocs build --strict`` (every link resolves, the API reference renders from the
docstrings) and the API page documents every name of ``cep.__all__`` that is not a plain value."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_the_site_builds_strictly_with_the_api_reference(tmp_path):
    import cep

    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stderr[-3000:]
    page = (tmp_path / "site" / "api" / "index.html").read_text()
    documented = set(re.findall(r'id="(cep\.[\w.]+)"', page))
    for name in ("ENV_ID", "parallel_env", "ConfinementEscapeEnv", "Planner", "PotentialField", "PursuitStrategy",
                 "SR2L", "Scaffold", "Policy", "load_policy", "trained_policy"):
        assert name in cep.__all__ and any(d.endswith(f".{name}") for d in documented), name
