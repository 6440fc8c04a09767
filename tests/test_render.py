import numpy as np
import pytest

from cep.sim.render import draw_frame, write_gif


def test_render_draws_the_scene(make_env):
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.array([1.0, 0.0], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    red = (frame[..., 0] > 200) & (frame[..., 1] < 60) & (frame[..., 2] < 60)
    green = (frame[..., 1] > 100) & (frame[..., 0] < 60) & (frame[..., 2] < 60)
    assert red.sum() > 50 and green.sum() > 5  # pursuers and the evader's path are drawn


def test_a_frame_of_an_empty_arena_has_no_pursuer_and_its_own_size(make_env):
    env = make_env(n_pursuers=0, render_mode="rgb_array")
    env.reset(seed=0, options={"evader": [0.0, 0.0]})
    frame = draw_frame(env.unwrapped, size_px=200)
    assert frame.shape == (200, 200, 3)
    red = (frame[..., 0] > 200) & (frame[..., 1] < 60) & (frame[..., 2] < 60)
    assert red.sum() == 0


def test_render_without_a_render_mode_warns_and_returns_none(make_env):
    env = make_env().unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_a_gif_holds_every_frame(tmp_path):
    import imageio.v2 as imageio

    frames = [np.full((20, 20, 3), 40 * k, dtype=np.uint8) for k in range(4)]
    path = write_gif(frames, tmp_path / "sub" / "x.gif", fps=5)
    read = imageio.mimread(path)
    assert len(read) == 4 and read[0].shape[:2] == (20, 20)
    assert int(read[3][..., 0].mean()) == 120
