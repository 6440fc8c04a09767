"""Play one episode and render it to a GIF and a PNG of the last frame.

    python -m cep.rollout                                # the PFM planner, default environment
    python -m cep.rollout --model outputs/.../model.zip  # a trained SAC / SR2L actor
    python -m cep.rollout --seed 3 --arena star --pursuers 50 --out outputs/rollout

Environment keywords go through ``--env KEY=VALUE`` (e.g. ``--env pursuer_max_speed=15``).
"""

from __future__ import annotations

import argparse
import ast
import json
from pathlib import Path
from typing import Callable

import gymnasium as gym
import numpy as np

import cep
from cep.planner import PotentialField
from cep.render import write_gif


def play(env: gym.Env, act: Callable[[np.ndarray], np.ndarray], seed: int, frames: bool = True,
         before_step: Callable[[np.ndarray], None] | None = None) -> dict:
    """Run one episode with ``act(obs) -> action``; returns the outcome and, if asked, the frames.

    ``before_step(obs)`` runs before each step (e.g. to record what the sensors read then).
    """
    obs, _ = env.reset(seed=seed)
    images = [env.render()] if frames else []
    total, steps = 0.0, 0
    while True:
        if before_step is not None:
            before_step(obs)
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total += reward
        steps += 1
        if frames:
            images.append(env.render())
        if terminated or truncated:
            break
    outcome = {"seed": seed, "steps": steps, "escaped": info["is_success"], "captured": info["captured"],
               "timed_out": info["timed_out"], "mean_reward_per_step": total / steps}
    return {"outcome": outcome, "frames": images, "info": info}


def _parse_env_overrides(items: list[str]) -> dict:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--env expects KEY=VALUE, got {item!r}")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", help="a saved SB3 model (.zip); the PFM planner when omitted")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--arena", default="rect200")
    parser.add_argument("--pursuers", type=int, default=30)
    parser.add_argument("--env", nargs="*", default=[], metavar="KEY=VALUE", help="more env keywords")
    parser.add_argument("--out", default="outputs/rollout", help="folder for episode.gif, last_frame.png, outcome.json")
    parser.add_argument("--fps", type=int, default=10)
    args = parser.parse_args(argv)

    kwargs = {"arena": args.arena, "n_pursuers": args.pursuers, **_parse_env_overrides(args.env)}
    env = gym.make(cep.ENV_ID, render_mode="rgb_array", **kwargs)
    if args.model:
        from stable_baselines3 import SAC

        model = SAC.load(args.model, device="cpu")
        act = lambda obs: model.predict(obs, deterministic=True)[0]  # noqa: E731
    else:
        planner = PotentialField()
        act = lambda obs: planner.action(env.unwrapped.sensed)  # noqa: E731
    result = play(env, act, args.seed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_gif(result["frames"], out / "episode.gif", fps=args.fps)
    import imageio.v2 as imageio

    imageio.imwrite(out / "last_frame.png", result["frames"][-1])
    (out / "outcome.json").write_text(json.dumps(result["outcome"], indent=2))
    print(json.dumps({**result["outcome"], "gif": str(out / "episode.gif")}))
    return result["outcome"]


if __name__ == "__main__":
    main()
