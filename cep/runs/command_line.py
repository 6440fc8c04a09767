"""The command lines' front end on Hydra: every job of a command composed and checked before Hydra starts (a bad value
is one line and exit status 2), Hydra's errors as one ConfigError naming the key, and ``@hydra.main`` around each
entry point's task. The one module of the package that touches Hydra's internals (``hydra._internal``): the Hydra
versions it supports are pinned in pyproject (``hydra-core>=1.3.2,<1.4``) and tested (tests/test_command_line.py).
"""

from __future__ import annotations

import re
import sys
from contextlib import contextmanager
from typing import Any, Callable, List, Sequence

from cep.runs.config import Config, ConfigError, dotted_get
from cep.runs.start_up import check_environment
from cep.runs.groups import CONF_DIR, CONF_PACKAGE
from cep.runs.typed_config import register_configs, to_config
from cep.sim.extras import install_line


def exit_with_config_error(err: ConfigError) -> None:
    """The command-line ending for a bad configuration: one line on stderr, exit status 2."""
    print(f"cep: config error: {err}", file=sys.stderr, flush=True)
    sys.exit(2)


# -- composing and checking a command before Hydra runs it ------------------------------------------------------

def _groups() -> set[str]:
    return {p.name for p in CONF_DIR.iterdir() if p.is_dir() and not p.name.startswith("_")} | {"hydra"}


def _override_text(overrides: Sequence[str]) -> dict[str, str]:
    """key -> value as typed, for every ``[+~]key=value`` of ``overrides``."""
    out = {}
    for item in overrides:
        key, _, value = item.partition("=")
        out[key.lstrip("+~").split("@")[0]] = value
    return out


def _hydra_error(err: Exception, overrides: Sequence[str]) -> ConfigError:
    """Hydra's composition error (several lines, a traceback hint) as one ConfigError naming the key."""
    from hydra.errors import MissingConfigException, OverrideParseException

    null = _null_group(overrides)
    if null is not None:
        return null
    typed = _override_text(overrides)
    text = str(err)
    first = next((line.strip() for line in text.splitlines() if line.strip()), type(err).__name__)
    parse = next((e for e in (err, err.__cause__, err.__context__) if isinstance(e, OverrideParseException)), None)
    if parse is not None:
        key, _, value = parse.override.partition("=")
        key = key.lstrip("+~")
        return ConfigError(key or "overrides", value if key else parse.override,
                           f"cannot parse this override: {str(parse).strip().splitlines()[0]}")
    if isinstance(err, MissingConfigException) and "hydra/launcher/submitit" in text:  # cep's slurm, local_cluster
        return ConfigError("hydra/launcher", typed.get("hydra/launcher", "submitit"), "the submitit launchers come "
                           f"with the 'cluster' extra: {install_line('cluster')}")
    if isinstance(err, MissingConfigException) and err.options is not None and err.missing_cfg_file:
        group = err.missing_cfg_file.rpartition("/")[0] or err.missing_cfg_file
        return ConfigError(group, typed.get(group, err.missing_cfg_file.rpartition("/")[2]),
                           f"must be one of {', '.join(err.options)} (the files of conf/{group}/)")
    cause = err.__cause__
    in_file = re.match(r"In '([\w/]+)/(\w+)': (.*)", first)  # an option of a group that cannot compose here
    if in_file and in_file.group(1) in _groups():
        detail = next((line.strip() for line in text.splitlines()[1:] if line.strip()), in_file.group(3))
        return ConfigError(in_file.group(1), in_file.group(2), f"this option does not compose with this command: "
                           f"{detail}")
    full_key = getattr(cause, "full_key", None)
    if full_key:
        key = re.sub(r"\[\d+\]$", "", full_key)
        msg = getattr(cause, "msg", str(cause)).splitlines()[0]
        if "not in" in msg or "Could not override" in text:
            msg = f"unknown key ({msg}; see cep/runs/config.py for the schema)"
        return ConfigError(key, typed.get(key, typed.get(full_key, "?")), msg)
    for key, value in typed.items():  # the message quotes the override or its key
        if key and (f"'{key}'" in text or f"{key}={value}" in text):
            return ConfigError(key, value, first)
    return ConfigError("overrides", " ".join(overrides), first)


@contextmanager
def hydra_errors(overrides: Sequence[str]):
    """Any exception of Hydra's composition (or of OmegaConf's) becomes one ConfigError."""
    try:
        yield
    except ConfigError:
        raise
    except Exception as err:
        raise _hydra_error(err, overrides) from None


def _null_group(overrides: Sequence[str]) -> ConfigError | None:
    """``group=null`` (Hydra: "Config group override must be a string or a list") as a ConfigError, if given."""
    groups = _groups()
    for item in overrides:
        key, _, value = item.partition("=")
        group = key.lstrip("+~").split("@")[0]
        if value == "null" and (group in groups or "/" in group):
            options = sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))
            return ConfigError(group, "null", f"must be one of {', '.join(options)}: a config group takes one of "
                               "its options; leave it out for its default")
    return None


def _sweep_jobs(base, loader) -> list[list[str]]:
    """The override lists of a multirun's jobs, as Hydra's basic sweeper makes them."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf

    params = base.hydra.sweeper.get("params")
    params = OmegaConf.to_container(params) if params is not None else {}
    arguments = [f"{k}={v}" for k, v in params.items()] + list(base.hydra.overrides.task)
    parsed = OverridesParser.create(config_loader=loader).parse_overrides(arguments)
    return [job for batch in BasicSweeper.split_arguments(parsed, None) for job in batch]


#: ``prepare(cfg, overrides, multirun) -> (cfg, extra Hydra overrides)``: an entry point's own start-up check
Prepare = Callable[[Config, List[str], bool], "tuple[Config, list[str]]"]


def precheck(config_name: str, overrides: Sequence[str], multirun: bool = False,
             prepare: Prepare | None = None) -> list[str]:
    """Compose and check every job of a command, as Hydra will, before Hydra starts: a ConfigError names the
    first bad value. Returns Hydra overrides to add (``prepare``'s, e.g. a resumed run's own folder)."""
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.types import RunMode
    from omegaconf import open_dict

    overrides = list(overrides)
    register_configs()
    extra: list[str] = []
    with initialize_config_module(config_module=CONF_PACKAGE, version_base="1.3"):
        loader = GlobalHydra.instance().config_loader()
        mode = RunMode.MULTIRUN if multirun else RunMode.RUN
        with hydra_errors(overrides):
            base = loader.load_configuration(config_name, overrides, run_mode=mode)
            jobs = [overrides]
            if multirun and str(base.hydra.sweeper.get("_target_", "")).endswith("BasicSweeper"):
                jobs = _sweep_jobs(base, loader)
        for job in jobs:
            with hydra_errors(job):
                raw = loader.load_sweep_config(base, job) if multirun else base
                with open_dict(raw):
                    del raw["hydra"]
                parsed = OverridesParser.create(config_loader=loader).parse_overrides(job)
            cfg = to_config(raw)
            groups = _groups()
            for override in parsed:
                key = override.key_or_group
                reason = None if key in groups or "/" in key else cfg.ignored(key)
                if reason:
                    try:
                        value = dotted_get(cfg, key)
                    except AttributeError:
                        value = override.get_value_element_as_str()
                    raise ConfigError(key, value, reason)
            if prepare is not None:
                cfg, extra = prepare(cfg, job, multirun)
            check_environment(cfg)
    return extra


def _skip_the_sweepers_second_composition() -> None:
    """Hydra's basic sweeper composes every job before launching it, to find a bad one early (~0.3 s a job here,
    a Table 1 sweep's 25 cells ~8 s); :func:`precheck` has just composed and checked each job the same way
    (``load_sweep_config``), so that pass would only repeat it. The launcher still composes each job to run it."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    BasicSweeper.validate_batch_is_legal = lambda self, batch: None


def hydra_entry(config_name: str, task: Callable[[Any, Any], Any], prepare: Prepare | None = None) -> None:
    """Run ``task(typed_config, hydra_config)`` under ``@hydra.main`` with ``cep/conf/<config_name>.yaml``.

    Every job of the command is composed and checked first (:func:`precheck`); a ConfigError, there or
    wherever it is raised later, ends the command with one line on stderr and exit status 2.
    """
    import hydra
    from hydra._internal.utils import get_args_parser
    from hydra.core.hydra_config import HydraConfig

    register_configs()
    args = get_args_parser().parse_args()  # argparse: a bad flag is one usage line and exit status 2
    informative = (args.help or args.hydra_help or args.shell_completion or args.experimental_rerun
                   or args.config_path or args.config_dir)
    if not informative:
        try:
            sys.argv += precheck(args.config_name or config_name, args.overrides, bool(args.multirun), prepare)
        except ConfigError as err:
            exit_with_config_error(err)
        if args.multirun:
            _skip_the_sweepers_second_composition()

    @hydra.main(config_path=f"pkg://{CONF_PACKAGE}", config_name=config_name, version_base="1.3")
    def main(cfg):
        try:
            return task(to_config(cfg), HydraConfig.get())
        except ConfigError as err:
            exit_with_config_error(err)

    main()


def quote_override(value: str) -> str:
    """``value`` as a Hydra override value, quoted so that any path survives Hydra's override grammar."""
    return "'" + str(value).replace("\\", "\\\\").replace("'", "\\'") + "'"

