"""The lean install: each feature beyond the paper's pipeline, used without its extra, says in one line which extra
to install (tested by hiding the extra's module from a fresh process)."""

import subprocess
import sys

import pytest

PROBE = """
import sys
for name in sys.argv[1].split(","):
    sys.modules[name] = None  # as if its extra were not installed
import cep
from cep.sim.extras import MissingExtra
try:
    exec(sys.argv[2])
except MissingExtra as err:
    print("refused:", err)
"""


@pytest.mark.parametrize("hidden, use, line", [
    ("pettingzoo", "cep.parallel_env()",
     "cep.parallel_env (the PettingZoo game) needs pettingzoo, of the 'pursuers' extra: "
     'pip install -e ".[pursuers]"'),
    ("rliable", "from cep.analysis.significance import seed_interval; seed_interval([[1.0, 2.0], [3.0, 4.0]])",
     "the headline's interval (rliable's stratified bootstrap) needs rliable, of the 'analysis' extra"),
    ("supersuit", "from cep.runs.train_pursuers import pursuer_vec_env; pursuer_vec_env(None, None, {})",
     "python -m cep.train_pursuers needs supersuit, of the 'pursuers' extra"),
])
def test_a_feature_without_its_extra_names_the_extra_to_install(hidden, use, line):
    out = subprocess.run([sys.executable, "-c", PROBE, hidden, use], capture_output=True, text=True).stdout
    assert out.startswith(f"refused: {line}"), out


def test_the_core_install_trains_and_evaluates_without_any_extra():
    hidden = "pettingzoo,supersuit,rliable,pandas,hydra_plugins.hydra_submitit_launcher"
    use = ("from cep.runs.train import train; from cep.runs.evaluate import evaluate; import cep.train, cep.evaluate; "
           "print('core imports')")
    out = subprocess.run([sys.executable, "-c", PROBE, hidden, use], capture_output=True, text=True)
    assert out.stdout.strip() == "core imports", out.stderr[-2000:]


@pytest.mark.parametrize("launcher", ["slurm", "local_cluster", "submitit_slurm"])
def test_a_submitit_launcher_without_the_cluster_extra_names_it(launcher):
    use = (f"from cep.runs.evaluate import check_command\n"
           f"try:\n    check_command(['agent=planner', 'hydra/launcher={launcher}'], multirun=True)\n"
           f"except Exception as err:\n    print('refused:', err)")
    out = subprocess.run([sys.executable, "-c", PROBE, "hydra_plugins.hydra_submitit_launcher", use],
                         capture_output=True, text=True).stdout
    assert out.startswith(f"refused: hydra/launcher='{launcher}': the submitit launchers come with the 'cluster' "
                          'extra: pip install -e ".[cluster]"'), out
