import numpy as np

from cep.analysis.plots import band_plot


def test_a_band_plot_is_written(tmp_path):
    rng = np.random.default_rng(0)
    curves = {"A": [rng.normal(size=60) for _ in range(3)], "B": [rng.normal(size=50), rng.normal(size=55)]}
    path = band_plot(curves, tmp_path / "band.png", "reward", "title", window=5, markers={"A": 20.0}, x_every=2)
    assert path.is_file() and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
