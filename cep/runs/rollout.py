"""Play one episode and render it to a GIF and a PNG of the last frame.

    python -m cep.rollout                                  # the PFM planner, default environment
    python -m cep.rollout --model outputs/.../<run>        # a trained run (folder or model.zip); SR2L deployed
    python -m cep.rollout --model <run> --policy actor     # an SR2L run's actor alone
    python -m cep.rollout --seed 3 --arena star --pursuers 50 --out outputs/rollout

Environment keywords go through ``--env KEY=VALUE`` (e.g. ``--env pursuer_max_speed=15``). With
``--model``, the run's own config gives the environment (arena, pursuers and ``--env`` override it).
"""

from __future__ import annotations

import argparse
import ast
import json
from pathlib import Path

from cep.agents.policies import SR2L_MODES, PlannerPolicy, load_policy, model_path
from cep.runs.episodes import run_episodes
from cep.sim.render import write_gif


def play(env_kwargs: dict, policy, seed: int) -> tuple[dict, list]:
    """One rendered episode: its outcome and its frames (the first after the reset, then one per step)."""
    frames = []
    episode, = run_episodes({**env_kwargs, "render_mode": "rgb_array"}, policy, [seed], batch=1,
                            observe=lambda k, env, obs: frames.append(env.render()))
    outcome = {"seed": seed, "steps": episode.steps, "escaped": episode.escaped, "captured": episode.captured,
               "timed_out": episode.timed_out, "mean_reward_per_step": episode.reward_per_step,
               "takeover_rate": episode.takeover_rate}
    return outcome, frames


def _env_override(item: str) -> tuple[str, object]:
    key, sep, value = item.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expects KEY=VALUE, got {item!r}")
    try:
        return key, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return key, value


def _integer(low: int, high: int | None = None):
    """An argparse type: an integer in [low, high]."""
    allowed = f"an integer in [{low}, {high}]" if high is not None else f"an integer >= {low}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {text!r}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be {allowed}, got {value}")
        return value
    return parse


def _model(text: str) -> Path:
    try:
        return model_path(text)
    except FileNotFoundError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(prog="python -m cep.rollout", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", type=_model, help="a trained run folder or its model.zip; the planner if omitted")
    parser.add_argument("--planner", default="pfm",
                        help="the planner played without --model: a conf/planner/ option, a planner config file of "
                             "one's own (a .yaml with _target_) or a class path (my_planners.WidestGap)")
    parser.add_argument("--policy", choices=SR2L_MODES, default="deployed", help="how an SR2L run acts")
    parser.add_argument("--seed", type=_integer(0, 2**32 - 1), default=0)
    parser.add_argument("--arena", help="an arena preset (default: rect200, or the run's arena)")
    parser.add_argument("--pursuers", type=_integer(0), help="number of pursuers (default: 30, or the run's)")
    parser.add_argument("--env", nargs="*", type=_env_override, default=[], metavar="KEY=VALUE",
                        help="more env keywords")
    parser.add_argument("--out", type=Path, default=Path("outputs/rollout"),
                        help="folder for episode.gif, last_frame.png, outcome.json")
    parser.add_argument("--fps", type=_integer(1), default=10)
    args = parser.parse_args(argv)

    if args.model:
        from cep.runs.config import ConfigError
        from cep.runs.run_files import load_run_config

        try:
            env_kwargs = load_run_config(args.model.parent).env_kwargs()
        except ConfigError as err:  # a model.zip outside its run folder, or a damaged config.yaml
            parser.error(f"argument --model: {err}")
        try:
            policy = load_policy(args.model, args.policy)
        except Exception as err:  # a damaged or foreign zip: SB3 and zipfile raise several types
            parser.error(f"argument --model: {args.model} is not a readable SB3 model: {err}")
    else:
        from cep.runs.config import ConfigError
        from cep.runs.groups import build_planner, group_option

        env_kwargs = {"arena": "rect200", "n_pursuers": 30}
        try:
            policy = PlannerPolicy(build_planner(group_option("planner", args.planner)))
        except ConfigError as err:
            parser.error(f"argument --planner: {err}")
    if args.arena is not None:
        env_kwargs["arena"] = args.arena
    if args.pursuers is not None:
        env_kwargs["n_pursuers"] = args.pursuers
    env_kwargs.update(dict(args.env))
    try:
        outcome, frames = play(env_kwargs, policy, args.seed)
    except (ValueError, TypeError) as err:  # the env refuses a keyword: one line, not a traceback
        parser.exit(2, f"{parser.prog}: error: environment: {err}\n")
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    write_gif(frames, out / "episode.gif", fps=args.fps)
    import imageio.v2 as imageio

    imageio.imwrite(out / "last_frame.png", frames[-1])
    (out / "outcome.json").write_text(json.dumps(outcome, indent=2))
    print(json.dumps({**outcome, "gif": str(out / "episode.gif")}))
    return outcome


if __name__ == "__main__":
    main()
