"""Copy a finished SR2L run's deployed policy into its actor (what ``train.distil_rounds`` does at the end of a
training), writing a new run folder: OUT/model.zip (the distilled model), OUT/model_before_distil.zip (the run's),
OUT/config.yaml (the run's, with the train.distil_* values used) and OUT/distil.json (what the distillation did).

    python scripts/distil.py RUN OUT [train.distil_rounds=4] [train.distil_episodes=500] [train.distil_epochs=10] \
        [train.distil_lr=1e-4] [train.distil_seed=4000000] [train.distil_loss=mse|direction] \
        [train.distil_teacher=deployed|<conf/planner option>] [train.distil_corrected_weight=1] \
        [train.cells=default|table1|table1_v1] [pursuit=<option>]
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
from cep.runs.run_files import load_run_config, save_run_config
from cep.runs.distil import distil_deployed
from cep.runs.train import BEFORE_DISTIL
from cep.runs.typed_config import with_overrides

#: what a distillation of a finished run may change
KEYS = ("train.distil_rounds", "train.distil_episodes", "train.distil_epochs", "train.distil_lr", "train.distil_seed",
        "train.distil_loss", "train.distil_teacher", "train.distil_corrected_weight", "train.cells", "pursuit")


def distil_run(run: Path, out: Path, overrides: list[str]) -> dict:
    from cep.agents.sr2l import SR2L
    from cep.agents.policies import model_path, saved_agent

    cfg = load_run_config(run)
    if "train.distil_rounds" not in (item.partition("=")[0] for item in overrides):
        overrides = ["train.distil_rounds=4", *overrides]  # the script's default, whatever the run's own
    cfg = replace(cfg, train=replace(cfg.train, distil_iterations=1))  # one distillation, whatever the run's own
    cfg = with_overrides(cfg, overrides, KEYS)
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
