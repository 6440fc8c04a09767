"""Kill a training run with SIGKILL at several points, resume it each time, and compare it with the same run left
alone; prints JSON.

    python scripts/benchmarks/kill_and_resume.py --out outputs/kill_test                     # the default run, 5 kills
    python scripts/benchmarks/kill_and_resume.py --out outputs/kill_actor -- experiment=study/actor_alone \
        train.episodes=40 train.distil_episodes=60

The run is ``python -m cep.train <overrides>`` into ``<out>/whole`` (uninterrupted) and ``<out>/killed``. The kills
of the second come from its own log (``train.log``): one before its first checkpoint (the run starts again from its
config), one a random time after each of its first checkpoints, one after each sealed distillation round, and one
right after its final evaluation starts; after each kill, ``python -m cep.train resume=<out>/killed``. At the end the
two runs' final evaluations, episode records, distillation records and models (every network tensor) are compared.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def train_command(run: Path, overrides: list[str], resume: bool) -> list[str]:
    if resume:
        return [sys.executable, "-m", "cep.train", f"resume={run}"]
    return [sys.executable, "-m", "cep.train", *overrides, "train.progress_bar=false", f"hydra.run.dir={run}"]


def log_lines(run: Path) -> list[str]:
    try:
        return (run / "train.log").read_text().splitlines()
    except FileNotFoundError:
        return []


def count(run: Path, marker: str) -> int:
    return sum(marker in line for line in log_lines(run))


#: the log lines a kill waits for (cep.runs.train and cep.runs.distil log them)
MARKERS = {"checkpoint": "] - checkpoint:", "distil": "distillation: round", "evaluation": "final evaluation:"}


def run_with_kills(run: Path, overrides: list[str], kills: list[tuple[str, int, float]]) -> tuple[list[dict], list]:
    """Run until ``metrics.json`` exists, killing at each (marker, how many of its lines, then seconds) in turn; the
    kills made, and those whose marker the run never reached (or that it outran)."""
    done, outran, attempts = [], [], 0
    pending = list(kills)
    while not (run / "metrics.json").is_file():
        resume = (run / "config.yaml").is_file()
        process = subprocess.Popen(train_command(run, overrides, resume), cwd=ROOT, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL, start_new_session=True)
        attempts += 1
        killed = None
        while process.poll() is None:
            if pending:
                marker, lines, delay = pending[0]
                if count(run, MARKERS[marker]) >= lines if marker != "start" else True:
                    time.sleep(delay)
                    if process.poll() is None:
                        os.killpg(process.pid, signal.SIGKILL)
                        process.wait()
                        killed = {"after": f"{marker} #{lines}" if marker != "start" else "start", "delay_s": delay,
                                  "attempt": attempts}
                    else:
                        outran.append(pending[0])
                    pending.pop(0)
                    break
            time.sleep(0.2)
        process.wait()
        if killed:
            done.append(killed)
        elif process.returncode not in (0, None):
            raise RuntimeError(f"attempt {attempts} failed with exit status {process.returncode}")
    return done, outran + pending


def compare(whole: Path, killed: Path) -> dict:
    from cep.agents.policies import saved_agent
    from cep.runs.checkpoints import fingerprint
    from cep.runs.records import read_rows

    def rows(run):
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in read_rows(run / "episodes.csv")]

    metrics = [json.loads((run / "metrics.json").read_text()) for run in (whole, killed)]
    if saved_agent(whole / "model.zip") == "sr2l":
        from cep.agents.sr2l import SR2L as cls
    else:
        from stable_baselines3 import SAC as cls
    models = [fingerprint(cls.load(run / "model.zip"))["policy"] for run in (whole, killed)]
    distil = [(m["train"] or {}).get("distil", {}).get("per_round") for m in metrics]
    return {"final_evaluation_equal": metrics[0]["metrics"] == metrics[1]["metrics"],
            "episode_records_equal": rows(whole) == rows(killed), "model_equal": models[0] == models[1],
            "distillation_equal": distil[0] == distil[1],
            "escape_rate": [m["metrics"]["escape_rate"] for m in metrics],
            "training_segments": [len(m["train"]["segments_wall_s"]) for m in metrics]}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--seed", type=int, default=0, help="the draw of the kill delays")
    parser.add_argument("--checkpoints", type=int, default=3, help="kills after this many checkpoints")
    parser.add_argument("--distil-rounds", type=int, default=0, help="kills after this many sealed rounds")
    parser.add_argument("--max-delay", type=float, default=30.0, help="seconds after a marker, drawn uniformly")
    parser.add_argument("overrides", nargs="*", help="cep.train overrides of both runs")
    args = parser.parse_args(argv)
    out = args.out.resolve()
    rng = random.Random(args.seed)
    start = time.perf_counter()
    subprocess.run(train_command(out / "whole", args.overrides, False), cwd=ROOT, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    whole_s = time.perf_counter() - start
    kills = [("start", 0, round(rng.uniform(5.0, 15.0), 1))]
    kills += [("checkpoint", k, round(rng.uniform(0.0, args.max_delay), 1)) for k in range(1, args.checkpoints + 1)]
    kills += [("distil", k, round(rng.uniform(0.0, args.max_delay), 1)) for k in range(1, args.distil_rounds + 1)]
    kills += [("evaluation", 1, round(rng.uniform(0.0, 1.0), 1))]
    start = time.perf_counter()
    done, missed = run_with_kills(out / "killed", args.overrides, kills)
    report = {"overrides": args.overrides, "uninterrupted_s": round(whole_s, 1),
              "killed_s": round(time.perf_counter() - start, 1), "kills": done,
              "kills_not_made": [{"after": f"{marker} #{lines}", "delay_s": delay} for marker, lines, delay in missed],
              **compare(out / "whole", out / "killed")}
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
