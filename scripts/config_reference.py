"""Write docs/configuration.md: every key of the run configs, its default and its meaning, from the schema itself.

    python scripts/config_reference.py            # rewrite docs/configuration.md
    python scripts/config_reference.py --check    # exit 1 if the file is not what the schema says (a test runs it)

Each key's meaning is its field's comment in the schema (cep/runs/config.py, cep/agents/sr2l.py), where the ranges
are stated and checked.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import io
import sys
import tokenize
import typing
from pathlib import Path

from cep.agents.sac_settings import SACConfig
from cep.agents.sr2l import Scaffold
from cep.runs import config
from cep.runs.pursuers_config import PursuerLearning, PursuersRun

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "configuration.md"
#: the sections of each command's config, in the order the page shows them
SECTIONS = [("", config.Config), ("arena.", config.ArenaConfig), ("env.", config.EnvConfig),
            ("agent.", config.AgentConfig), ("agent.sac.", SACConfig), ("agent.scaffold.", Scaffold),
            ("train.", config.TrainConfig), ("eval.", config.EvalConfig), ("deploy.", config.DeployConfig),
            ("learn.", PursuerLearning)]
COMMANDS = {"python -m cep.train": config.TrainRun, "python -m cep.evaluate": config.EvaluateRun,
            "python -m cep.train_pursuers": PursuersRun}


def field_comments(cls) -> dict[str, str]:
    """Each field's comment: the comment lines just above it and the one at its line's end, joined."""
    source = inspect.getsource(cls)
    comments: dict[int, str] = {}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            comments[tok.start[0]] = tok.string.lstrip("#").strip()
    lines = source.splitlines()
    out = {}
    for number, line in enumerate(lines, start=1):
        stripped = line.strip()
        name = stripped.split(":")[0].strip()
        if ":" not in stripped or not name.isidentifier() or stripped.startswith(("def ", "class ", "#", "@")):
            continue
        if not line.startswith("    ") or line.startswith("     "):
            continue
        above, k = [], number - 1
        while k >= 1 and lines[k - 1].strip().startswith("#"):
            above.insert(0, comments.get(k, ""))
            k -= 1
        own = comments.get(number, "")
        out[name] = " ".join(part for part in (*above, own) if part)
    return out


def default_text(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
        if dataclasses.is_dataclass(value):
            return "(section)"
    else:
        return "(required)"
    return "null" if value is None else f"`{value!r}`".replace("'", '"') if isinstance(value, str) else f"`{value}`"


def section_rows(prefix: str, cls) -> list[str]:
    comments = field_comments(cls)
    hints = typing.get_type_hints(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if dataclasses.is_dataclass(hints.get(f.name)):
            continue
        meaning = comments.get(f.name, "").replace("|", "\\|")
        rows.append(f"| `{prefix}{f.name}` | {default_text(f)} | {meaning} |")
    return rows


def page() -> str:
    lines = ["# Configuration: every key", "",
             "Generated from the schema by `python scripts/config_reference.py` (a test checks it is current): each "
             "key's default and meaning are its field's in `cep/runs/config.py` and `cep/agents/sr2l.py`, where the "
             "ranges are checked. A value is either used exactly as given or refused before anything runs, with one "
             "line `cep: config error: key=value: allowed range or reason` and exit status 2. Groups (`conf/`) set "
             "several keys at once: `arena`, `agent`, `planner`, `pursuit`, `ratios`, `experiment`, `sweep`, "
             "`debug` ([reproducing.md](reproducing.md)).", ""]
    for command, schema in COMMANDS.items():
        names = {f.name for f in dataclasses.fields(schema)}
        shown = [p.rstrip(".") for p, _ in SECTIONS if p and p.rstrip(".").split(".")[0] in names]
        lines.append(f"- `{command}`: the top-level keys and " + ", ".join(f"`{s}.*`" for s in shown))
    lines.append("")
    for prefix, cls in SECTIONS:
        title = prefix.rstrip(".") or "top level"
        lines += [f"## {title}", "", "| key | default | meaning |", "|---|---|---|", *section_rows(prefix, cls), ""]
    top = {"resume": config.TrainRun, "model": config.EvaluateRun}
    lines += ["## command-specific top-level keys", "", "| key | default | meaning |", "|---|---|---|"]
    for name, cls in top.items():
        f = next(f for f in dataclasses.fields(cls) if f.name == name)
        lines.append(f"| `{name}` | {default_text(f)} | {field_comments(cls).get(name, '')} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="exit 1 if docs/configuration.md is out of date")
    args = parser.parse_args(argv)
    text = page()
    if args.check:
        if not PAGE.is_file() or PAGE.read_text() != text:
            sys.exit("docs/configuration.md is out of date: run python scripts/config_reference.py")
        return
    PAGE.write_text(text)
    print(f"wrote {PAGE.relative_to(ROOT)} ({len(text.splitlines())} lines)")


if __name__ == "__main__":
    main()
