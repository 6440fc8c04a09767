"""Run records on disk: csv tables of rows (episodes, evaluations) read back with their types; json files, models
and copies written atomically; the one way a figure is written; folders sealed by a manifest, so that a set of files
is complete or absent; episode outcomes as bits; the code version that made them."""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Sequence


def write_rows(rows: Sequence[dict], path: str | Path, first_fields: Sequence[str] = ()) -> None:
    """``rows`` (dicts sharing their first row's keys) as a csv; ``first_fields`` lead the columns.

    Written through a temporary file renamed into place: a reader sees the old table or the new one, whole.
    """
    if not rows:
        return
    path = Path(path)
    fields = list(first_fields) + [k for k in rows[0] if k not in first_fields]
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, path)


def read_rows(path: str | Path) -> list[dict]:
    """Rows of a csv written by :func:`write_rows`, with bools and numbers parsed (empty cells dropped)."""
    def parse(v: str):
        if v in ("True", "False"):
            return v == "True"
        try:
            return int(v)
        except ValueError:
            try:
                return float(v)
            except ValueError:
                return v

    with open(path) as f:
        # a short row (a truncated file) lacks cells: they are dropped like empty ones, never parsed as None
        return [{k: parse(v) for k, v in row.items() if v not in ("", None) and k is not None}
                for row in csv.DictReader(f)]


def write_json(data, path: str | Path) -> Path:
    """``data`` as indented json, through a temporary file renamed into place: a reader sees all of it or none."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)
    return path


def save_model(model, path: str | Path) -> Path:
    """An SB3 ``model`` saved as ``path`` (a ``.zip``), through a temporary file renamed into place: a crash leaves the
    previous file, never half of the new one."""
    path = Path(path)
    tmp = path.with_name(path.stem + ".tmp.zip")  # SB3 appends .zip to a name without it
    model.save(tmp)
    os.replace(tmp, path)
    return path


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Lay out and write a matplotlib figure; returns the path. The package's figures are ``matplotlib.figure.Figure``
    objects, never pyplot's: importing or plotting with cep leaves the user's backend and open figures alone."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    return Path(path)


def copy_file(source: str | Path, path: str | Path) -> Path:
    """``source`` copied to ``path`` through a temporary file renamed into place (a crash leaves the previous file)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    shutil.copyfile(source, tmp)
    os.replace(tmp, path)
    return path


def sha256_file(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


#: the last file of a sealed folder: each file's size and sha256
MANIFEST = "MANIFEST.json"


class BrokenFolder(Exception):
    """A sealed folder that is not a complete, intact set (the message says why)."""


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def seal_folder(tmp: Path, final: Path, names: Sequence[str], **fields) -> Path:
    """The files ``names`` of the folder ``tmp`` flushed to disk, a manifest of their sizes and sha256 (with
    ``fields``) written last, and ``tmp`` renamed to ``final`` (replacing it): a crash at any moment leaves the old
    ``final`` or the new one, whole."""
    files = {}
    for name in names:
        _fsync(tmp / name)
        files[name] = {"bytes": (tmp / name).stat().st_size, "sha256": sha256_file(tmp / name)}
    (tmp / (MANIFEST + ".tmp")).write_text(json.dumps({**fields, "files": files}, indent=2))
    _fsync(tmp / (MANIFEST + ".tmp"))
    os.replace(tmp / (MANIFEST + ".tmp"), tmp / MANIFEST)  # last: from here on the set is complete
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    return final


def read_manifest(folder: Path, required: Sequence[str] = (), allowed: Sequence[str] | None = None) -> dict:
    """The manifest of a sealed folder whose every file matches it, naming every one of ``required`` and nothing
    beyond ``allowed`` (when given); :class:`BrokenFolder` saying what is wrong."""
    try:
        manifest = json.loads((folder / MANIFEST).read_text())
    except FileNotFoundError:
        raise BrokenFolder(f"{MANIFEST} missing (an interrupted write)") from None
    except (OSError, ValueError) as err:
        raise BrokenFolder(f"{MANIFEST} unreadable: {err}") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("files"), dict) or \
            not set(required) <= set(manifest["files"]) <= set(allowed if allowed is not None else manifest["files"]):
        raise BrokenFolder(f"{MANIFEST} is not a complete manifest of {', '.join(required) or 'its files'}")
    for name, entry in manifest["files"].items():
        path = folder / name
        if not path.is_file():
            raise BrokenFolder(f"{name} missing")
        if not isinstance(entry, dict) or path.stat().st_size != entry.get("bytes"):
            raise BrokenFolder(f"{name} has {path.stat().st_size} bytes, the manifest says {entry.get('bytes')}")
        if sha256_file(path) != entry.get("sha256"):
            raise BrokenFolder(f"{name} differs from the manifest's sha256")
    return manifest


def portable(value, root: str | Path):
    """``value`` (a JSON-like object) with every string that is a path under ``root`` made relative to it, so that a
    committed record holds no machine's paths."""
    root = str(Path(root).resolve())
    if isinstance(value, dict):
        return {key: portable(item, root) for key, item in value.items()}
    if isinstance(value, list):
        return [portable(item, root) for item in value]
    if isinstance(value, str) and (value == root or value.startswith(root + "/")):
        return value[len(root) + 1:] or "."
    return value


def code_version(checkout: str | Path, paths: Sequence[str] = ("cep", "conf", "scripts")) -> str:
    """The git commit ``checkout`` is at, with ``+changes`` where its ``paths`` differ from it; ``unknown`` outside
    a git checkout."""
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=checkout, capture_output=True, text=True).stdout.strip()

    head = git("rev-parse", "HEAD")
    return (head or "unknown") + ("+changes" if head and git("status", "--porcelain", "--", *paths) else "")


def bits(flags) -> str:
    """Booleans as a hex string, episode k at bit k (little-endian), the outcomes' compact record."""
    return sum(1 << k for k, flag in enumerate(flags) if flag).to_bytes((len(flags) + 7) // 8, "little").hex()


def unbits(text: str, n: int) -> list[bool]:
    """The ``n`` booleans of :func:`bits`."""
    value = int.from_bytes(bytes.fromhex(text), "little")
    return [bool(value >> k & 1) for k in range(n)]
