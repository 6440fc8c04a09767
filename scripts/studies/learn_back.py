"""Pursuers that learn back: a fictitious-play loop of ``cep.train_pursuers`` and the evader retrained against every
generation so far; writes results/learn_back/ and keeps the strongest pursuers as ``pursuit=strongest``.

    python scripts/studies/learn_back.py                          # 3 generations of seed 1, about 1.5 h of one core
    python scripts/studies/learn_back.py --seeds 0 1 2 --generations 4
    python scripts/studies/learn_back.py --pursuer-base none       # pursuers that learn from scratch, not a residual
    python scripts/studies/learn_back.py --screen                  # RESIDUAL's settings chosen on the tuning bank
    python scripts/studies/learn_back.py --report-only

Generation 0's evader is the benchmark's run of ``--evader0`` (``study/mixture``, the best actor alone, by default)
and the seed. Generation g >= 1: pursuers learn against evader g - 1 (one PPO policy shared by every pursuer,
``--pursuer-timesteps`` pursuer-steps, 50 pursuers, V' = R' = 1), by default a residual on the interceptors
(``learn.base=intercept`` and RESIDUAL's settings: they start as the interceptors and learn a correction, so a
generation is never the weak random policy PPO starts from); then evader g is SR2L retrained from evader g - 1's
nets against a uniform mixture of the interceptors and pursuers 1..g (fictitious play: every past opponent stays in
its training, ``experiment=study/actor_alone pursuit=mixture train.init_from=<evader g - 1>``, 100 episodes a Table 1
cell each and 2 DAgger rounds of 500 episodes: ``--train-override``). Every evader then plays every generation's
pursuers and the intercepting ones on the same 1000 test-bank episodes of 50 pursuers, V' = R' = 1 (actor alone). A
generation's exploitability, each side's: how far the other side's best response moves the escape rate, the
pursuers' (evader g - 1 against pursuers g - 1, or the interceptors for g = 1, minus against pursuers g) and the
evader's (evader g minus evader g - 1, both against pursuers g). The strongest pursuers, those the evaders escape
least on average on the first 1000 tuning-bank episodes of the same cell (every evader plays every opponent there
too: the choice is not made on the episodes the benchmark then reports), are copied to results/learn_back/strongest/
(what conf/pursuit/strongest.yaml plays). Resumable: each training resumes from its checkpoints, each evaluation
is kept in outcomes.json the moment it is played.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from cep.analysis.report import markdown_table
from cep.analysis.significance import paired
from cep.runs.banks import named_bank
from cep.runs.groups import group_option
from cep.runs.records import bits, code_version, unbits, write_json
from cep.runs.scheduler import command
from cep.runs.studies import runner

ROOT = Path(__file__).resolve().parents[2]  # the repository: the studies run from it and write under it
run = runner(ROOT)

CELL = ["pursuers=50", "ratios=v1_r1"]
#: the banks every evader plays every opponent on: the test bank's matrix is reported, the tuning bank's chooses the
#: strongest pursuers (a choice made on the test bank would flatter the benchmark's column that plays them)
BANKS = ("test", "tuning")
#: residual pursuers' settings, chosen on the tuning bank (docs/results/learn-back.md): a smaller starting noise than
#: PPO's (a standard deviation of 0.37 Vp_max, not 1) and the capture and escape rewards alone (no closing shaping)
RESIDUAL = ["learn.log_std_init=-1", "learn.closing_weight=0"]
#: the settings ``--screen`` compares (RESIDUAL's closing weight and the default --pursuer-timesteps come from it)
SCREEN = {"closing 0.1, 1M steps": ["learn.closing_weight=0.1", "learn.timesteps=1000000"],
          "closing 0, 1M steps": ["learn.closing_weight=0", "learn.timesteps=1000000"],
          "closing 0, 3M steps": ["learn.closing_weight=0", "learn.timesteps=3000000"]}


def evader_run(args, seed: int, g: int) -> Path:
    if g == 0:
        name = f"{args.evader0}_seed{seed}"
        for folder in (ROOT / "outputs" / "benchmark" / "runs", ROOT / "results" / "paper" / "models"):
            if (folder / name / "model.zip").is_file():
                return folder / name
        raise SystemExit(f"no {args.evader0} run of seed {seed}: train it (python scripts/studies/benchmark.py "
                         f"--rows {args.evader0} --seeds {seed})")
    return args.work / f"seed{seed}" / f"evader_g{g}"


def pursuers_run(args, seed: int, g: int) -> Path:
    return args.work / f"seed{seed}" / f"pursuers_g{g}"


def trained(folder: Path) -> bool:
    return (folder / "metrics.json").is_file()


def train_generation(args, seed: int, g: int) -> None:
    """Generation g's pursuers against evader g - 1, then evader g against them (each resumed where it stopped)."""
    pursuers, evader = pursuers_run(args, seed, g), evader_run(args, seed, g)
    if not trained(pursuers):
        shutil.rmtree(pursuers, ignore_errors=True)  # a PPO run has no checkpoints: an interrupted one starts again
        residual = [] if args.pursuer_base == "none" else [f"learn.base={args.pursuer_base}", *RESIDUAL]
        run(command("cep.train_pursuers", f"learn.evader_model={evader_run(args, seed, g - 1)}", "eval.policy=actor",
                    f"learn.timesteps={args.pursuer_timesteps}", *residual, f"seed={seed}", *CELL,
                    f"hydra.run.dir={pursuers}"))
    if not trained(evader):
        if (evader / "checkpoints").is_dir():
            run(command("cep.train", f"resume={evader}"))
        else:
            run(command("cep.train", f"experiment={args.evader_experiment}", f"seed={seed}",
                        f"train.init_from={evader_run(args, seed, g - 1)}", "pursuit=mixture",
                        f"pursuit.strategies={past_opponents(args, seed, g)}", *args.train_override,
                        "train.progress_bar=false", f"hydra.run.dir={evader}"))


def past_opponents(args, seed: int, g: int) -> str:
    """Hydra's override of ``pursuit.strategies``: the interceptors and pursuers 1..g, each drawn as often."""
    learned = [f"{{_target_:cep.agents.learned_pursuit.LearnedPursuit,model:'{pursuers_run(args, seed, k)}'}}"
               for k in range(1, g + 1)]
    return "[" + ",".join(["intercept", *learned]) + "]"


def opponents(args, seed: int) -> dict[str, dict]:
    """The pursuit strategies the evaders play: the interceptors and each generation's learned pursuers."""
    found = {"intercept": {"_target_": "cep.sim.pursuit.Intercept"}}
    for g in range(1, args.generations + 1):
        found[f"g{g}"] = {"_target_": "cep.agents.learned_pursuit.LearnedPursuit",
                          "model": str(pursuers_run(args, seed, g))}
    return found


def play(evader: Path, pursuit: dict, episodes: int, first_seed: int | None = None) -> list[bool]:
    """The evader's actor alone against ``pursuit`` on the first episodes of the test bank (or from ``first_seed``:
    another bank's), 50 pursuers, V' = R' = 1."""
    from dataclasses import replace

    import torch

    from cep.agents.policies import load_policy
    from cep.runs.episodes import run_episodes
    from cep.runs.run_files import load_run_config

    torch.set_num_threads(1)
    cfg = replace(load_run_config(evader), pursuers=50, speed_ratio=1.0, sensing_ratio=1.0, pursuit=pursuit)
    first = named_bank("test") if first_seed is None else first_seed
    seeds = list(range(first, first + episodes))
    return [e.escaped for e in run_episodes(cfg.env_kwargs(), load_policy(evader, "actor"), seeds)]


def outcome_key(bank: str, seed: int, g: int, name: str) -> str:
    """outcomes.json's key of evader g against ``name`` (the test bank's keys carry no bank)."""
    return f"{'' if bank == 'test' else bank + '/'}{seed}/evader_g{g}/{name}"


def evaluate(args, seed: int, outcomes: dict, path: Path) -> None:
    code = code_version(ROOT)
    for bank in BANKS:
        for g in range(args.generations + 1):
            for name, pursuit in opponents(args, seed).items():
                key = outcome_key(bank, seed, g, name)
                if outcomes.get(key, {}).get("episodes") == args.episodes:
                    continue
                escaped = play(evader_run(args, seed, g), pursuit, args.episodes, first_seed=named_bank(bank))
                outcomes[key] = {"episodes": len(escaped), "escaped": bits(escaped), "code": code}
                path.parent.mkdir(parents=True, exist_ok=True)
                write_json(dict(sorted(outcomes.items())), path)
                print(f"{key}: {100 * sum(escaped) / len(escaped):.1f}%", flush=True)


def same_choice(previous: Path, strongest: dict) -> bool:
    """Whether the report already written chose the same (seed, generation): its committed copy is theirs."""
    chosen = json.loads(previous.read_text()).get("strongest", {}) if previous.is_file() else {}
    return (chosen.get("seed"), chosen.get("generation")) == (strongest["seed"], strongest["generation"])


def report(args, outcomes: dict) -> dict:
    def escapes(seed, g, name, bank="test"):
        found = outcomes.get(outcome_key(bank, seed, g, name))
        return unbits(found["escaped"], found["episodes"]) if found else None

    def pct(flags):
        return round(100 * sum(flags) / len(flags), 2)

    summary, matrix, generations = {"episodes": args.episodes, "cell": "V1.0_R1.0_m50", "seeds": {}}, [], []
    for seed in args.seeds:
        entry = {"matrix": {}, "generations": []}
        names = list(opponents(args, seed))
        for g in range(args.generations + 1):
            row = {name: escapes(seed, g, name) for name in names}
            entry["matrix"][f"evader_g{g}"] = {n: pct(e) for n, e in row.items() if e}
            matrix.append([seed, f"evader {g}", *("-" if not e else f"{pct(e):g}" for e in row.values())])
        for g in range(1, args.generations + 1):
            before = escapes(seed, g - 1, "intercept" if g == 1 else f"g{g - 1}")
            against = escapes(seed, g - 1, f"g{g}")
            answered = escapes(seed, g, f"g{g}")
            if not (before and against and answered):
                continue
            pursuers_test, evader_test = paired(against, before), paired(answered, against)
            generation = {"generation": g, "pursuers_drop": round(pct(before) - pct(against), 2),
                          "pursuers_p": pursuers_test.p, "evader_gain": round(pct(answered) - pct(against), 2),
                          "evader_p": evader_test.p}
            entry["generations"].append(generation)
            generations.append([seed, g, f"{pct(before):g} -> {pct(against):g}", f"{generation['pursuers_drop']:g}",
                                f"{pursuers_test.p:.3g}", f"{pct(against):g} -> {pct(answered):g}",
                                f"{generation['evader_gain']:g}", f"{evader_test.p:.3g}"])
        tuning = {n: [escapes(seed, g, n, "tuning") for g in range(args.generations + 1)] for n in names if
                  n != "intercept"}
        means = {n: sum(map(pct, v)) / len(v) for n, v in tuning.items() if all(v)}  # every evader played on it
        if means:
            entry["strongest"] = min(means, key=means.get)
            entry["strongest_mean_escape_tuning"] = round(means[entry["strongest"]], 2)
            test = [entry["matrix"][e].get(entry["strongest"]) for e in entry["matrix"]]
            entry["strongest_mean_escape"] = round(sum(test) / len(test), 2) if None not in test else None
            entry["tuning_mean_escape"] = {n: round(m, 2) for n, m in means.items()}
        summary["seeds"][str(seed)] = entry
    # each seed's strongest, the least escaped of them chosen; a tie goes to the lower seed as a number (not as the
    # strings, where "10" < "2")
    best = [(e["strongest_mean_escape_tuning"], int(seed), int(e["strongest"][1:]))
            for seed, e in summary["seeds"].items() if "strongest" in e]
    if best:
        mean, seed, chosen = min(best)
        summary["strongest"] = {"seed": seed, "generation": chosen, "mean_escape_tuning": mean,
                                "mean_escape": summary["seeds"][str(seed)]["strongest_mean_escape"]}
        source, strongest = pursuers_run(args, seed, chosen), args.out / "strongest"
        if (source / "model.zip").is_file():
            strongest.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source / "model.zip", strongest / "model.zip")
            # the run's config, its paths relative to the repository (no machine's paths in results/)
            (strongest / "config.yaml").write_text((source / "config.yaml").read_text().replace(f"{ROOT}/", ""))
        elif not same_choice(args.out / "learn_back.json", summary["strongest"]) or not (
                strongest / "model.zip").is_file():  # the committed copy is another generation's, or none
            raise SystemExit(f"learn_back: the strongest pursuers (seed {seed}, generation {chosen}) are not "
                             f"on this machine ({source / 'model.zip'}): train them (without --report-only)")
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(summary, args.out / "learn_back.json")
    heads = ["seed", "evader", "intercept", *(f"pursuers {g}" for g in range(1, args.generations + 1))]
    lines = ["# Pursuers that learn back", "",
             f"Escape % of each generation's evader (its actor alone) on the same {args.episodes} test-bank episodes "
             "of 50 pursuers, V' = R' = 1, against the interceptors and each generation's learned pursuers.", "",
             *markdown_table(heads, matrix), "",
             "Exploitability per generation: the pursuers' best response (escape of evader g - 1 before, against the "
             "interceptors for g = 1 or pursuers g - 1, and against pursuers g) and the evader's (evader g - 1 and "
             "evader g against pursuers g), in points, with McNemar's exact p on the same episodes.", "",
             *markdown_table(["seed", "generation", "pursuers learn: escape", "drop", "p", "evader learns: escape",
                              "gain", "p"], generations), ""]
    if best:
        choice = summary["strongest"]
        lines += ["Mean escape of every evader against each generation's pursuers on the first "
                  f"{args.episodes} tuning-bank episodes of the same cell (what chooses the strongest):", "",
                  *markdown_table(["seed", *(f"pursuers {g}" for g in range(1, args.generations + 1))],
                                  [[s, *(mean_cell(e.get("tuning_mean_escape", {}), f"g{g}")
                                         for g in range(1, args.generations + 1))]
                                   for s, e in summary["seeds"].items()]), "",
                  f"Strongest pursuers (the least escaped on average over every evader, on the tuning bank): seed "
                  f"{seed}, generation {chosen}, {choice['mean_escape_tuning']:g}% mean escape there "
                  + ("" if choice["mean_escape"] is None else f"({choice['mean_escape']:g}% on the test bank)")
                  + "; `pursuit=strongest` plays them."]
    (args.out / "learn_back.md").write_text("\n".join(lines) + "\n")
    return summary


def mean_cell(means: dict, name: str) -> str:
    return f"{means[name]:g}" if name in means else "-"


def screen(args, seed: int) -> dict:
    """RESIDUAL's choice (``--screen``): generation 1's residual pursuers under each of SCREEN's settings, against
    generation 0's evader, scored by cep.train_pursuers' own evaluation (the evader's escape on the first 200
    tuning-bank episodes), beside the interceptors on the same episodes; writes screen.md."""
    evader, found = evader_run(args, seed, 0), {}
    for name, settings in SCREEN.items():
        folder = args.work / f"seed{seed}" / "screen" / name.replace(" ", "_").replace(",", "")
        if not trained(folder):
            run(command("cep.train_pursuers", f"learn.evader_model={evader}", "eval.policy=actor",
                        f"learn.base={args.pursuer_base}", "learn.log_std_init=-1", *settings, f"seed={seed}", *CELL,
                        f"hydra.run.dir={folder}"))
        metrics = json.loads((folder / "metrics.json").read_text())["against_learned"]
        learned_on = metrics["seed_bank"]
        found[name] = round(100 * metrics["metrics"]["escape_rate"], 2)
    base = play(evader, {"_target_": group_option("pursuit", args.pursuer_base)["_target_"]},
                learned_on["episodes"], first_seed=learned_on["first_seed"])  # the same episodes
    found[f"the interceptors ({args.pursuer_base})"] = round(100 * sum(base) / len(base), 2)
    rows = [[name, f"{pct:g}"] for name, pct in found.items()]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "screen.md").write_text("\n".join([
        "# Residual pursuers' settings, on the tuning bank", "",
        f"Generation 1's pursuers (a residual on {args.pursuer_base}, learn.log_std_init=-1) against generation 0's "
        f"evader ({evader.name}, its actor alone): its escape % on the first {learned_on['episodes']} tuning-bank "
        "episodes of "
        "50 pursuers, V' = R' = 1 (lower: stronger pursuers).", "",
        *markdown_table(["pursuers", "escape %"], rows), ""]))
    return found


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--evader0", choices=("mixture", "actor_alone"), default="mixture",
                        help="generation 0's evader: the benchmark's run of this row and the seed")
    parser.add_argument("--pursuer-base", choices=("intercept", "none"), default="intercept",
                        help="what the pursuers learn a residual on (none: a policy from scratch)")
    parser.add_argument("--generations", type=int, default=3)
    parser.add_argument("--pursuer-timesteps", type=int, default=3_000_000)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--work", type=Path, default=None, help="default: outputs/learn_back (outputs/"
                        "learn_back_plain with --pursuer-base none)")
    parser.add_argument("--out", type=Path, default=None, help="default: results/learn_back (results/learn_back/"
                        "plain with --pursuer-base none): a study's folders and outcomes are its settings' own")
    parser.add_argument("--evader-experiment", default="study/actor_alone")
    parser.add_argument("--train-override", nargs="*", default=["train.episodes=100", "train.distil_rounds=2"],
                        metavar="KEY=VALUE", help="the evader's budget (default: 100 SR2L episodes, 2 DAgger rounds)")
    parser.add_argument("--screen", action="store_true", help="compare the residual pursuers' settings (SCREEN) on "
                        "the tuning bank for the first seed, then stop")
    parser.add_argument("--report-only", action="store_true")
    args = parser.parse_args(argv)
    if args.screen and args.pursuer_base == "none":
        parser.error("--screen compares residual pursuers: give --pursuer-base intercept")
    plain = args.pursuer_base == "none"
    args.work = args.work or ROOT / "outputs" / ("learn_back_plain" if plain else "learn_back")
    args.out = args.out or ROOT / "results" / "learn_back" / ("plain" if plain else "")
    args.work, args.out = args.work.resolve(), args.out.resolve()
    path = args.out / "outcomes.json"
    outcomes = json.loads(path.read_text()) if path.is_file() else {}
    if args.screen:
        screen(args, args.seeds[0])
        print((args.out / "screen.md").read_text())
        return
    if not args.report_only:
        for seed in args.seeds:
            for g in range(1, args.generations + 1):
                train_generation(args, seed, g)
            evaluate(args, seed, outcomes, path)
    report(args, outcomes)
    print((args.out / "learn_back.md").read_text())


if __name__ == "__main__":
    main()
