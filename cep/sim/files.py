"""What tells one version of a file from another: the key of the per-process caches of what run folders and models
hold (a model's kind and nets, a run's config), so a file rewritten in place is read again."""

from __future__ import annotations

from pathlib import Path


def file_version(path: str | Path) -> tuple[str, int, int, int]:
    """What tells one version of a file from another, for the per-process caches of what a run folder holds (its
    model's kind and nets in :mod:`cep.agents.policies`, its config in
    :func:`cep.runs.run_files.load_run_config`): real path, inode, mtime, size."""
    stat = Path(path).stat()
    return str(Path(path).resolve()), stat.st_ino, stat.st_mtime_ns, stat.st_size
