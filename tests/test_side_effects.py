"""Importing cep changes nothing global: matplotlib's backend is the user's (a notebook keeps its inline plots)."""

import subprocess
import sys

PROBE = """
import importlib, pkgutil, sys
import matplotlib
matplotlib.use("svg")  # the user's choice, made before cep is imported
import cep
for module in pkgutil.walk_packages(cep.__path__, "cep."):
    importlib.import_module(module.name)
import numpy as np
from cep.sim.env import ConfinementEscapeEnv
from cep.sim.render import draw_frame
from cep.analysis.plots import band_plot
env = ConfinementEscapeEnv()
env.reset(seed=0)
frame = draw_frame(env, 64)
band_plot({"a": [np.arange(30.0)]}, sys.argv[1], "y", "t", window=5)
print(matplotlib.get_backend(), frame.shape, "matplotlib.pyplot" in sys.modules)
"""


def test_importing_every_module_and_drawing_leave_the_user_s_matplotlib_backend(tmp_path):
    out = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path / "band.png")], capture_output=True, text=True,
                         check=True).stdout.split("\n")[-2]
    assert out == "svg (64, 64, 3) False"
    assert (tmp_path / "band.png").stat().st_size > 1000
