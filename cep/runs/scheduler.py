"""The studies' runner: independent steps of a pipeline, ``jobs`` at a time, each as soon as the steps it needs have
finished (:func:`run_steps`); the commands they run (:func:`command`, :func:`run_command`); in-process jobs spread
over processes (:func:`in_processes`); and the record of the machine that ran them (:func:`machine`).

``scripts/reproduce.py`` and every study of ``scripts/studies/`` use it, so that no core waits for a whole phase: the
planner's sweeps start while the SR2L training still runs, and each policy's sweep starts when its own training ends.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, ThreadPoolExecutor, as_completed, wait
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence


@dataclass(frozen=True)
class Step:
    """One unit of work: a name (unique), what ``run`` runs (a command line, a function: the scheduler does not look),
    and the names of the steps it needs."""

    name: str
    command: Any
    after: tuple[str, ...] = ()


def run_steps(steps: Sequence[Step], jobs: int, run: Callable[[Any], float]) -> dict[str, float]:
    """Run every step, at most ``jobs`` at a time; ``run(command)`` returns the step's wall seconds.

    Of the steps whose ``after`` have all finished, the one listed first starts first (list the long
    ones first). The first failure (an exception of ``run``) is raised once the running steps have
    ended; no step starts after it. Returns each step's wall seconds, by name. ValueError for a
    repeated name, a dependency on no listed step, or ``jobs < 1``.
    """
    if jobs < 1:
        raise ValueError(f"jobs={jobs}: must be at least 1")
    names = [step.name for step in steps]
    if len(set(names)) != len(names):
        raise ValueError(f"step names repeat: {sorted(n for n in set(names) if names.count(n) > 1)}")
    unknown = {dep for step in steps for dep in step.after} - set(names)
    if unknown:
        raise ValueError(f"steps depend on no listed step: {sorted(unknown)}")
    pending, running, done, timing = list(steps), {}, set(), {}
    failure: BaseException | None = None
    with ThreadPoolExecutor(jobs) as pool:
        while running or (pending and failure is None):
            for step in [s for s in pending if set(s.after) <= done]:
                if len(running) == jobs or failure is not None:
                    break
                pending.remove(step)
                running[pool.submit(run, step.command)] = step
            if not running:  # nothing can start and nothing runs: the rest wait on each other
                raise ValueError(f"steps wait on each other: {[s.name for s in pending]}")
            finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for future in finished:
                step = running.pop(future)
                failure = failure or _record(future, step, timing, done)
    if failure is not None:
        raise failure
    return timing


def _record(future: Future, step: Step, timing: dict, done: set) -> BaseException | None:
    error = future.exception()
    if error is None:
        timing[step.name] = future.result()
        done.add(step.name)
    return error


def command(*args: str) -> list[str]:
    """``python -m <args>`` with this interpreter: a step's command."""
    return [sys.executable, "-m", *args]


def run_command(cmd: list[str], cwd: Path, env: dict | None = None) -> float:
    """Run one command from ``cwd`` (shown first, as it runs), raising on a non-zero exit; its wall seconds."""
    start = time.perf_counter()
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, cwd=cwd, check=True, env=None if env is None else {**os.environ, **env})
    return round(time.perf_counter() - start, 1)


def in_processes(function: Callable, items: Sequence[tuple], jobs: int) -> Iterator[tuple[tuple, Any]]:
    """``function(*item)`` for every item, ``jobs`` processes at a time (forked: SubprocVecEnv and numba's compiled
    code come along), yielding (item, result) as each finishes, so a study can keep every result the moment it has
    it."""
    with ProcessPoolExecutor(jobs, mp_context=get_context("fork")) as pool:
        futures = {pool.submit(function, *item): item for item in items}
        for future in as_completed(futures):
            yield futures[future], future.result()


def machine() -> dict:
    """The machine a measurement ran on: node, Python, processor, cores, system and its load."""
    return {"node": platform.node(), "python": platform.python_version(),
            "processor": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
            "system": platform.platform(), "load_average_1_5_15_min": [round(x, 2) for x in os.getloadavg()]}
