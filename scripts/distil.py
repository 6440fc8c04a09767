"""Copy a finished SR2L run's deployed policy into its actor (what ``train.distil_rounds`` does at the end of a
training), writing a new run folder: OUT/model.zip (the distilled model), OUT/model_before_distil.zip (the run's),
OUT/config.yaml (the run's, with the train.distil_* values used) and OUT/distil.json (what the distillation did).

    python scripts/distil.py RUN OUT [train.distil_rounds=4] [train.distil_episodes=500] [train.distil_epochs=10] \
        [train.distil_lr=1e-4] [train.distil_seed=4000000] [train.distil_loss=mse|direction] \
        [train.distil_teacher=deployed|<conf/planner option>] [train.cells=default|table1|table1_v1] [pursuit=<option>]
    python -m cep.evaluate model=OUT eval.policy=actor          # the distilled actor alone
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from dataclasses import replace
from pathlib import Path

from cep.runs.config import ConfigError
from cep.runs.groups import group_option
from cep.runs.run_files import load_run_config, save_run_config
from cep.runs.distil import distil_deployed
from cep.runs.train import BEFORE_DISTIL

KEYS = {"train.distil_rounds": int, "train.distil_episodes": int, "train.distil_epochs": int,
        "train.distil_lr": float, "train.distil_seed": int, "train.distil_loss": str, "train.distil_teacher": str,
        "train.cells": str, "pursuit": str}


def distil_run(run: Path, out: Path, overrides: list[str]) -> dict:
    from cep.agents.sr2l import SR2L
    from cep.agents.policies import model_path, saved_agent

    cfg = load_run_config(run)
    values = {}
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or key not in KEYS:
            raise ConfigError("overrides", item, f"must be KEY=VALUE with KEY one of {', '.join(KEYS)}")
        try:
            values[key.split(".")[-1]] = KEYS[key](text)
        except ValueError:
            raise ConfigError(key, text, f"must be {'an integer' if KEYS[key] is int else 'a number'}") from None
    pursuit = values.pop("pursuit", None)  # the distillation's pursuers: a conf/pursuit/ option (the run's own)
    if pursuit is not None:
        cfg = replace(cfg, pursuit=group_option("pursuit", pursuit))
    cfg = replace(cfg, train=replace(cfg.train, **{"distil_rounds": 4, **values})).check()
    zip_path = model_path(run)
    if saved_agent(zip_path) != "sr2l":
        raise ConfigError("run", str(run), "holds an IAC model: the distillation copies SR2L's deployed policy")
    if out.exists():
        raise ConfigError("out", str(out), "exists already: give a new folder")
    out.mkdir(parents=True)
    shutil.copy(zip_path, out / BEFORE_DISTIL)
    teacher, student = (SR2L.load(out / BEFORE_DISTIL, device=cfg.device) for _ in range(2))
    info = distil_deployed(student, teacher, cfg)
    student.save(out / "model.zip")
    save_run_config(cfg, out / "config.yaml")
    (out / "distil.json").write_text(json.dumps({"run": str(run), **info}, indent=1))
    return info


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    try:
        info = distil_run(args.run, args.out, args.overrides)
    except (ConfigError, FileNotFoundError) as err:
        sys.exit(f"cep: {err}")
    print(json.dumps({k: v for k, v in info.items() if k != "per_round"}))


if __name__ == "__main__":
    main()
