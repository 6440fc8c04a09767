"""Monte-Carlo evaluation on a paired seed bank: episode k starts from ``reset(seed=first + k)`` for every agent.

    python -m cep.evaluate model=outputs/.../<run>                     # an SR2L run, deployed (actor + scaffold)
    python -m cep.evaluate model=outputs/.../<run> eval.policy=actor   # its actor alone
    python -m cep.evaluate agent=iac model=outputs/.../<run>           # an IAC run (the name labels the results)
    python -m cep.evaluate agent=planner pursuers=50 ratios=v1_r1        # the planner (PFM) in a Table 1 cell
    python -m cep.evaluate agent=planner planner=search                  # another planner alone
    python -m cep.evaluate model=<run> arena=star eval.episodes=1000
    python -m cep.evaluate model=<run> deploy.lookahead=3 deploy.beta=0   # the same actor, another test-time scaffold

Any arena, pursuer count and ratios can be set; ``env.*`` (the observation and reward model)
comes from the run's own config, so the policy sees what it was trained on (with ``model=``, a
value given for ``env.*``, ``agent.sac.*``, ``agent.scaffold.*`` or ``planner.*`` is refused; an SR2L run can be
deployed with another ``deploy.beta`` or ``deploy.lookahead`` than it was trained with). Episodes run in
lockstep batches (one batched network call per step). The output folder gets ``evaluation.json``
(:func:`evaluate_policy`'s result: rates with 95% Wilson intervals, mean escape time, mean reward
per step, the planner's take-over rate) and ``episodes.csv`` (one row per seed). A folder that
already holds ``evaluation.json`` is skipped, so a re-run sweep only computes the missing cells.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Sequence

import numpy as np

from cep.agents.policies import DeployedSR2L, PlannerPolicy, Policy, load_policy, model_path, saved_agent
from cep.runs.command_line import hydra_entry, precheck
from cep.runs.config import Config, ConfigError, DeployConfig, EvaluateRun, dotted_get
from cep.runs.start_up import check_environment
from cep.runs.run_files import load_run_config
from cep.runs.banks import bank_name
from cep.runs.episodes import Episode, run_episodes, seed_bank
from cep.runs.records import write_json, write_rows
from cep.runs.stats import wilson_interval

log = logging.getLogger("cep.evaluate")
RESULT_FILE = "evaluation.json"


def summarise(episodes: Sequence[Episode]) -> dict:
    """Escape / capture / time-out rates with 95% intervals, mean escape time (steps), mean reward per step,
    and the mean planner take-over rate per episode where the policy tells it."""
    n = len(episodes)
    out: dict = {"episodes": n}
    for name, flag in (("escape", "escaped"), ("capture", "captured"), ("timeout", "timed_out")):
        k = sum(getattr(e, flag) for e in episodes)
        lo, hi = wilson_interval(k, n)
        out[f"{name}_rate"] = k / n
        out[f"{name}_rate_ci95"] = [lo, hi]
    escape_steps = [e.steps for e in episodes if e.escaped]
    out["mean_escape_steps"] = float(np.mean(escape_steps)) if escape_steps else None
    out["std_escape_steps"] = float(np.std(escape_steps)) if escape_steps else None
    out["mean_reward_per_step"] = float(np.mean([e.reward_per_step for e in episodes]))
    out["mean_episode_steps"] = float(np.mean([e.steps for e in episodes]))
    rates = [e.takeover_rate for e in episodes if e.takeover_rate is not None]
    out["mean_takeover_rate"] = float(np.mean(rates)) if rates else None
    return out


def evaluate_policy(policy: Policy, cfg: Config, env_kwargs: dict,
                    model: str | None = None) -> tuple[dict, list[Episode]]:
    """Play ``cfg.eval.episodes`` episodes of the seed bank: the result, in the one schema of
    ``evaluation.json`` (``metrics.json`` adds the training record), and the episodes."""
    start = time.perf_counter()
    episodes = run_episodes(env_kwargs, policy, seed_bank(cfg.eval.first_seed, cfg.eval.episodes), cfg.eval.batch)
    header = evaluation_header(cfg)
    return {"agent": header["agent"], "policy": policy.label, "model": model, "cell": header["cell"],
            "seed_bank": header["seed_bank"], "metrics": summarise(episodes),
            "wall_s": round(time.perf_counter() - start, 2), "env": env_kwargs}, episodes


def evaluation_header(cfg: Config) -> dict:
    """What names an evaluation before it is played: the agent, the cell, the seed bank (a saved result with
    another of these is not the one asked for)."""
    first = cfg.eval.first_seed
    return {"agent": cfg.agent.name,
            "cell": {"pursuers": cfg.pursuers, "speed_ratio": cfg.speed_ratio, "sensing_ratio": cfg.sensing_ratio,
                     "arena": cfg.arena.spec()},
            "seed_bank": {"name": bank_name(first), "first_seed": first, "episodes": cfg.eval.episodes}}


def resolve_model(cfg: EvaluateRun, overridden: Sequence[str] = ()) -> tuple[EvaluateRun, Path | None]:
    """The config to evaluate in (the run's own ``env.*`` for ``model=<run>``) and the model's zip, checked.

    A run brings its ``env.*`` and its agent's settings (``agent.sac``, ``agent.scaffold``, ``planner``):
    a value of those that differs from the schema's default, or a key among ``overridden`` (the command line's
    keys), would be ignored, so it is refused. Raises ConfigError.
    """
    if cfg.model is None:
        if cfg.agent.name != "planner":
            raise ConfigError("model", None, f"agent={cfg.agent.name} needs model=<a trained run folder or model.zip>")
        return cfg, None
    try:
        zip_path = model_path(cfg.model)
    except FileNotFoundError as err:
        raise ConfigError("model", cfg.model, str(err)) from None
    try:
        trained_as = saved_agent(zip_path)
    except Exception as err:  # a damaged or foreign zip: SB3 and zipfile raise several types
        raise ConfigError("model", cfg.model, f"{zip_path} is not a readable SB3 model: {err}") from None
    if trained_as != cfg.agent.name:
        raise ConfigError("agent", cfg.agent.name, f"model={cfg.model} was trained as agent={trained_as}; "
                          f"evaluate it with agent={trained_as} (the name labels the results)")
    try:
        run = load_run_config(zip_path.parent)
    except ConfigError as err:  # a model.zip outside its run folder: its env and agent settings are unknown
        raise ConfigError("model", cfg.model, f"{err.name}={err.value}: {err.allowed}") from None
    default = EvaluateRun()
    given = [key for key in overridden if key.split(".")[0] == "planner"]
    if given or cfg.planner != default.check().planner:
        key = given[0] if given else "planner"
        raise ConfigError(key, _planner_value(cfg.planner, key), f"with model=, the planner comes from the run "
                          f"({run.planner!r} there): leave planner out")
    for section in ("env", "agent.sac", "agent.scaffold"):
        mine, schema = dotted_get(cfg, section), dotted_get(default, section)
        for key, value in asdict(mine).items():
            if value != asdict(schema)[key] or f"{section}.{key}" in overridden:
                raise ConfigError(f"{section}.{key}", value, f"with model=, {section}.* comes from the run's own "
                                  f"config ({section}.{key}={asdict(dotted_get(run, section))[key]!r} there): "
                                  "leave it out")
    return replace(cfg, env=run.env), zip_path


def _planner_value(planner: dict, key: str):
    """The value of ``key`` (``planner`` or ``planner.<...>``) in a planner config, for a message."""
    for part in key.split(".")[1:]:
        planner = planner.get(part, "?") if isinstance(planner, dict) else "?"
    return planner


def policy_for(cfg: EvaluateRun) -> tuple[Policy, EvaluateRun, str | None]:
    """The policy to evaluate, the config to evaluate it in, and its model path.

    ``model=<run>``: its policy (``eval.policy``), in the command line's arena, pursuers and ratios
    but with the run's own ``env.*`` (:func:`resolve_model`) and, for an SR2L run deployed, ``deploy.*`` in its
    scaffold (:func:`redeploy`); agent=planner: the planner.
    """
    cfg, zip_path = resolve_model(cfg)
    return build_policy(cfg, zip_path), cfg, None if zip_path is None else str(zip_path)


def build_policy(cfg: EvaluateRun, zip_path: Path | None) -> Policy:
    """The planner (no model) or the model's ``eval.policy``, with ``deploy.*`` in its scaffold; ``cfg`` resolved."""
    if zip_path is None:
        policy = PlannerPolicy(cfg.build_planner())
    else:
        policy = load_policy(zip_path, cfg.eval.policy, cfg.device)
    redeploy(policy, cfg.deploy)
    return policy


def redeploy(policy: Policy, deploy: DeployConfig) -> None:
    """Put ``deploy.*`` into the deployed scaffold of ``policy``; ConfigError naming the key where the policy is no
    deployed SR2L or its scaffold refuses the value."""
    overrides = deploy.overrides()
    if not overrides:
        return
    if not isinstance(policy, DeployedSR2L):
        key, value = next(iter(overrides.items()))
        raise ConfigError(f"deploy.{key}", value, f"changes the scaffold of an SR2L run deployed (agent=sr2l, "
                          f"eval.policy=deployed, a scaffold that had not faded out); this policy is {policy.label}")
    policy.scaffold = deploy.apply(policy.scaffold)


def _prepare(cfg: EvaluateRun, overrides: list[str], multirun: bool):
    """The command line's start-up check (before Hydra starts): the model and the run's env."""
    keys = [item.partition("=")[0].lstrip("+~") for item in overrides]
    resolved, zip_path = resolve_model(cfg, keys)
    if cfg.deploy.overrides():  # load the model once here, so a deploy.* it cannot take fails before any job
        build_policy(resolved, zip_path)
    return resolved, []


def write_result(result: dict, episodes: Sequence[Episode], out_dir: Path, name: str = RESULT_FILE) -> dict:
    """``episodes.csv`` and the result json (written last and atomically: its presence means complete)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    # a field the policy does not report (planner_steps of the planner or an actor alone) is left out
    write_rows([{k: v for k, v in asdict(e).items() if v is not None} for e in episodes], out_dir / "episodes.csv")
    write_json(result, out_dir / name)
    return result


def evaluate(cfg: EvaluateRun, out_dir: str | Path) -> dict:
    """Evaluate into ``out_dir`` (skipped when its ``evaluation.json`` exists); returns the result."""
    import torch

    out_dir = Path(out_dir)
    done = out_dir / RESULT_FILE
    if done.is_file():
        saved = json.loads(done.read_text())
        asked = json.loads(json.dumps(evaluation_header(cfg)))  # as saved: tuples become lists
        differs = {key: saved.get(key) for key, value in asked.items() if saved.get(key) != value}
        if not differs:
            log.info("%s exists: cell already evaluated, skipping", done)
            return saved
        log.warning("%s holds another evaluation (%s): evaluating again", done, differs)
    torch.set_num_threads(cfg.torch_threads)
    policy, cfg, model = policy_for(cfg)
    env_kwargs = check_environment(cfg)
    result, episodes = evaluate_policy(policy, cfg, env_kwargs, model)
    if cfg.deploy.overrides():
        result["deploy"] = cfg.deploy.overrides()  # the test-time scaffold differs from the run's own
    result = write_result(result, episodes, out_dir)
    log.info("%s", describe(result))
    return result


def describe(result: dict) -> str:
    """One line of a result, for logs."""
    m, c = result["metrics"], result["cell"]
    time_s = None if m["mean_escape_steps"] is None else round(m["mean_escape_steps"], 1)
    takeover = "" if m["mean_takeover_rate"] is None else f"; planner take-over {m['mean_takeover_rate']:.3f}"
    return (f"{result['policy']}, {c['pursuers']} pursuers, V'={c['speed_ratio']:g}, R'={c['sensing_ratio']:g}: "
            f"escape {m['escape_rate']:.3f} [{m['escape_rate_ci95'][0]:.3f}, {m['escape_rate_ci95'][1]:.3f}], "
            f"capture {m['capture_rate']:.3f}, time-out {m['timeout_rate']:.3f}; escape time {time_s} steps"
            f"{takeover} ({m['episodes']} episodes, {result['wall_s']} s)")


def check_command(overrides: list[str], multirun: bool = False) -> list[str]:
    """What ``python -m cep.evaluate <overrides>`` checks before Hydra starts (ConfigError on a bad value)."""
    return precheck("evaluate", overrides, multirun, _prepare)


def main() -> None:
    hydra_entry("evaluate", lambda cfg, hydra_cfg: evaluate(cfg, hydra_cfg.runtime.output_dir)["metrics"][
        "escape_rate"], _prepare)


if __name__ == "__main__":
    main()
