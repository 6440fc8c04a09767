"""The studies' runner (cep.runs.studies) and report helpers (cep.analysis.studies): what a re-run skips, how
partial results read; and the study scripts that use them."""

import json
import shutil
from pathlib import Path

import pytest

from cep.analysis.studies import mean_escape, per_seed, verdicts_against
from cep.runs.records import bits, unbits
from cep.runs.studies import CELLS, Plan, cell_folder


def write_evaluation(folder: Path, cell: tuple, episodes: int, bank: str = "test") -> None:
    path = folder / cell_folder(cell) / "evaluation.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"seed_bank": {"name": bank, "first_seed": 7_000_000, "episodes": episodes}}))


def test_an_evaluation_is_planned_until_every_cell_holds_the_episodes_asked_on_the_test_bank(tmp_path):
    for cell in CELLS:
        write_evaluation(tmp_path, cell, 300)
    plan = Plan()
    plan.evaluate("pfm", ["agent=planner"], tmp_path, 300)
    assert plan.steps() == []
    plan.evaluate("pfm", ["agent=planner"], tmp_path, 1000)  # another count: both multiruns again
    assert [step.name for step in plan.steps()] == ["pfm_0", "pfm_1"]
    write_evaluation(tmp_path, CELLS[0], 300, bank="tuning")
    plan = Plan()
    plan.evaluate("pfm", ["agent=planner"], tmp_path, 300)  # the default cell on the wrong bank: only its multirun
    assert [step.name for step in plan.steps()] == ["pfm_1"]
    assert "pursuers=30" in plan.steps()[0].command


def test_a_finished_training_is_skipped_and_a_new_one_is_what_its_evaluations_wait_for(tmp_path):
    plan = Plan()
    (tmp_path / "done").mkdir()
    (tmp_path / "done" / "metrics.json").write_text("{}")
    assert plan.train("done", tmp_path / "done", ["agent=sr2l"]) == ()
    assert plan.train("new", tmp_path / "new", ["agent=sr2l", "seed=1"]) == ("new",)
    [step] = plan.steps()
    assert step.name == "new" and "seed=1" in step.command and "eval.bank=test" in step.command


def test_a_mean_needs_every_cell_and_a_seed_without_a_value_keeps_its_place():
    rows = [{"escape_pct": 90.0 + k} for k in range(len(CELLS))]
    assert mean_escape(rows) == pytest.approx(92.5)
    assert mean_escape(rows[:-1]) is None
    assert per_seed([93.4, None, 92.6]) == "93.4 / - / 92.6"
    assert per_seed([None, None]) == "-"


def test_verdicts_are_counted_per_kind():
    rows = [{"vs_pfm": "above"}, {"vs_pfm": "tied"}, {"vs_pfm": "above"}, {}]
    assert verdicts_against(rows, "pfm") == {"above": 2, "tied": 1, "below": 0}


def test_the_pursuit_study_trains_against_each_strategy_on_the_seeds_asked(tmp_path, study):
    from types import SimpleNamespace

    pursuit = study("pursuit")

    def trained(strategy_seeds=None):
        args = SimpleNamespace(seeds=[0, 1, 2], strategies=["paper", "intercept"], reuse=None, work=tmp_path,
                               strategy_seeds=strategy_seeds)
        return sorted({(e["label"], e["seed"]) for e in pursuit.evaders(args) if e["trained_against"] == "intercept"})

    assert trained() == [("iac", 0), ("sr2l", 0), ("sr2l_actor", 0)]  # by default the first of --seeds
    assert trained(strategy_seeds=[0, 2]) == [("iac", 0), ("iac", 2), ("sr2l", 0), ("sr2l", 2), ("sr2l_actor", 0),
                                              ("sr2l_actor", 2)]


def test_the_deviations_study_trains_one_value_apart_and_skips_what_results_already_hold(tmp_path, study):
    deviations = study("deviations")

    args = deviations.argument_parser().parse_args(["--rows", "3", "7", "--seeds", "0", "1",
                                                    "--work", str(tmp_path / "w"), "--out", str(tmp_path / "out")])
    args.reuse = None
    steps = {s.name: s for s in deviations.plan(args).steps()}
    trainings = {name: step.command for name, step in steps.items() if name.startswith("train")}
    assert set(trainings) == {"train_default_seed0", "train_default_seed1", "train_row3_seed0", "train_row3_seed1"}
    assert "env.observation=state" in trainings["train_row3_seed1"] and "seed=1" in trainings["train_row3_seed1"]
    assert not any(c.startswith("env.") for c in trainings["train_default_seed1"])  # the default, one value apart
    assert all("eval.bank=tuning" in step.command for step in steps.values())  # never the test bank
    assert {"row7_default_0", "row7_paper_0"} <= set(steps)  # PFM alone at both gains
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "deviations.json").write_text(json.dumps([{"row": 3, "seed": 1}, {"row": 7, "seed": None}]))
    names = {s.name for s in deviations.plan(args).steps()}
    assert "train_row3_seed1" not in names and "train_row3_seed0" in names
    assert not any(n.startswith("row7") for n in names)


def test_the_oracle_study_plays_each_chunk_once_and_pairs_the_oracle_with_the_best_planner(tmp_path, study, capsys):
    oracle = study("oracle")

    argv = ["--rows", "pfm", "oracle_20", "--strategies", "intercept", "--cells", "10", "--episodes", "3",
            "--chunk", "2", "--jobs", "1", "--out", str(tmp_path)]
    oracle.main(argv)
    rows = (tmp_path / "episodes.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 3 and rows[0].startswith("row,strategy,cell,seed,escaped")
    assert [r.split(",")[3] for r in rows[1:4]] == ["7000000", "7000001", "7000002"]  # the test bank's first
    found = json.loads((tmp_path / "oracle.json").read_text())
    cell = next(c for c in found["cells"] if c["row"] == "oracle_20")
    assert cell["best_planner"] == "pfm" and cell["episodes"] == 3 and cell["verdict"] in ("above", "tied", "below")
    assert set(found["spent"]) == {"pfm/intercept/V1.0_R1.0_m10", "oracle_20/intercept/V1.0_R1.0_m10"}
    capsys.readouterr()
    oracle.main(argv)  # everything played: nothing again
    assert "0 chunks to play" in capsys.readouterr().out
    assert (tmp_path / "episodes.csv").read_text().splitlines() == rows


def test_the_benchmark_keeps_each_outcome_as_bits_pairs_with_the_best_planner_and_plays_it_once(tmp_path, study,
                                                                                               capsys):
    benchmark = study("benchmark")

    flags = [True, False, False, True, True, False, False, False, True]
    assert unbits(bits(flags), len(flags)) == flags and bits(flags) == "1901"
    argv = ["--rows", "pfm", "actor_alone", "--strategies", "intercept", "--cells", "10", "--episodes", "3",
            "--seeds", "0", "--no-train", "--jobs", "1", "--work", str(tmp_path / "work"), "--out", str(tmp_path)]
    benchmark.main(argv)  # actor_alone's seed 0: the committed run (results/paper/models/)
    outcomes = json.loads((tmp_path / "outcomes.json").read_text())
    assert set(outcomes) == {"pfm/-/intercept/V1.0_R1.0_m10", "actor_alone/0/intercept/V1.0_R1.0_m10"}
    assert all(o["episodes"] == 3 for o in outcomes.values())
    found = json.loads((tmp_path / "benchmark.json").read_text())
    learned = next(c for c in found["cells"] if c["row"] == "actor_alone")
    planner = next(c for c in found["cells"] if c["row"] == "pfm")
    mine = unbits(outcomes["actor_alone/0/intercept/V1.0_R1.0_m10"]["escaped"], 3)
    assert learned["escape_pct"] == round(100 * sum(mine) / 3, 2) and learned["best_planner"] == "pfm"
    assert learned["verdict"] in ("above", "tied", "below") and "verdict" not in planner
    assert found["runs"]["actor_alone"]["0"] == "results/paper/models/actor_alone_seed0"
    assert "finetune" not in found["runs"]  # no seed of it trained: no folder named
    page = (tmp_path / "benchmark.md").read_text()
    whole = 6 * len(benchmark.STRATEGIES) * len(benchmark.default_rows("test"))  # one seed, six cells a column
    assert f"2 of {whole} in all" in page and "| pfm | " + " | ".join(
        "1/6" if s == "intercept" else "0/6" for s in benchmark.STRATEGIES) + " |" in page
    assert "mixture_motion" in benchmark.default_rows("tuning") and "mixture_motion" not in benchmark.default_rows(
        "test") and "search" in benchmark.default_rows("test")  # screened out on the tuning bank
    capsys.readouterr()
    benchmark.main(argv)
    assert "0 (row, seed, strategy, cell) to play" in capsys.readouterr().out
    with pytest.raises(SystemExit) as replayed:  # played again: the same episodes
        benchmark.main([*argv, "--replay"])
    assert replayed.value.code == 0 and "2 replayed, 0 differing" in capsys.readouterr().out
    changed = {**outcomes, "pfm/-/intercept/V1.0_R1.0_m10": {**outcomes["pfm/-/intercept/V1.0_R1.0_m10"],
                                                             "escaped": bits([not e for e in unbits(
                                                                 outcomes["pfm/-/intercept/V1.0_R1.0_m10"]["escaped"],
                                                                 3)])}}
    (tmp_path / "outcomes.json").write_text(json.dumps(changed))
    with pytest.raises(SystemExit) as replayed:
        benchmark.main([*argv, "--replay"])
    assert replayed.value.code == "1 differing: pfm/-/intercept/V1.0_R1.0_m10"
    with pytest.raises(SystemExit, match="nothing to replay"):  # no record of 5 episodes: not a pass
        benchmark.main([*argv, "--replay", "--episodes", "5"])
    (tmp_path / "outcomes.json").write_text(json.dumps(outcomes))
    tuning = tmp_path / "tuning"  # the same rows on the tuning bank: other episodes, their own file, no oracle
    benchmark.main([*argv[:-2], "--bank", "tuning", "--out", str(tuning), "--rows", "pfm"])
    screened = json.loads((tuning / "benchmark.json").read_text())
    assert screened["bank"] == "tuning" and "oracle_pct" not in screened["cells"][0]
    assert json.loads((tuning / "outcomes.json").read_text()).keys() == {"pfm/-/intercept/V1.0_R1.0_m10"}
    from cep.agents.planner import PotentialField
    from cep.runs.banks import named_bank
    from cep.runs.episodes import run_episodes
    from cep.agents.policies import PlannerPolicy

    kwargs = benchmark.env_kwargs(benchmark.argparse.Namespace(), "pfm", None, "intercept", (1.0, 1.0, 10))
    first = named_bank("tuning")
    played = [e.escaped for e in run_episodes(kwargs, PlannerPolicy(PotentialField()), range(first, first + 3))]
    assert unbits(json.loads((tuning / "outcomes.json").read_text())["pfm/-/intercept/V1.0_R1.0_m10"]["escaped"],
                  3) == played


def test_the_benchmark_trains_what_is_missing_after_the_actor_alone_run_it_starts_from(tmp_path, study):
    benchmark = study("benchmark")
    done = tmp_path / "work" / "runs" / "actor_alone_seed1"  # seed 1's trained; seed 2's is not
    done.mkdir(parents=True)
    (done / "model.zip").write_bytes(b"")
    (done / "metrics.json").write_text("{}")
    args = benchmark.argparse.Namespace(seeds=[1, 2], rows=["finetune", "oracle_distil", "oracle_anchored_2"],
                                        work=tmp_path / "work", reuse=tmp_path / "reuse", train_override=[])
    steps = {step.name: step for step in benchmark.trainings(args)}
    assert set(steps) == {"train_finetune_1", "distil_oracle_distil_1", "train_actor_alone_2", "train_finetune_2",
                          "distil_oracle_distil_2", "train_mixture_iterated_1", "train_mixture_iterated_2",
                          "distil_oracle_anchored_1", "distil_oracle_anchored_2", "distil_oracle_anchored_2_1",
                          "distil_oracle_anchored_2_2"}  # each base trained too, the bases' bases as well
    assert steps["distil_oracle_anchored_2_2"].after == ("distil_oracle_anchored_2",)
    assert steps["train_finetune_1"].after == () and steps["distil_oracle_distil_1"].after == ()  # its base is done
    assert steps["train_finetune_2"].after == ("train_actor_alone_2",) == steps["distil_oracle_distil_2"].after
    assert steps["distil_oracle_anchored_1"].after == ("train_mixture_iterated_1",)
    assert f"train.init_from={done}" in steps["train_finetune_1"].command
    assert "train.distil_teacher=oracle_anchored" in steps["distil_oracle_anchored_2"].command
    distilled = tmp_path / "work" / "runs" / "oracle_anchored_2_seed1"  # distilled already: its bases are not needed
    distilled.mkdir(parents=True)
    (distilled / "model.zip").write_bytes(b"")
    args.rows = benchmark.default_rows("test")  # the planners among them
    steps = {step.name for step in benchmark.trainings(args)}
    assert "distil_oracle_anchored_2_2" in steps and "distil_oracle_anchored_2_1" not in steps
    assert not any("pfm" in name or "search" in name for name in steps)


def test_the_benchmark_pairs_each_method_with_the_run_it_starts_from(tmp_path, study):
    benchmark = study("benchmark")
    # --seeds chose seed 2 to play: the report still covers seed 0's recorded outcomes
    args = benchmark.argparse.Namespace(bank="tuning", episodes=4, seeds=[2], out=tmp_path, work=tmp_path / "work",
                                        reuse=tmp_path / "reuse")
    target = ("intercept", (1.0, 1.0, 50))
    played = {"pfm": [0, 0, 1, 1], "mixture": [0, 0, 0, 1], "mixture_iterated": [1, 1, 1, 1]}
    outcomes = {benchmark.key(row, None if row == "pfm" else 0, *target): {
        "episodes": 4, "escaped": bits([bool(f) for f in flags]), "captured": bits([not f for f in flags])}
        for row, flags in played.items()}
    summary = benchmark.report(args, outcomes)
    assert summary["against_base"] == [{"row": "mixture_iterated", "base": "mixture", "seed": 0, "escape_pct": 100.0,
                                         "base_pct": 25.0, "only_row": 3, "only_base": 0, "p": 0.25,
                                         "verdict": "tied"}]  # McNemar's exact: 2 * 0.5^3
    assert "| mixture_iterated | mixture | 0 | 100 | 25 | 3 / 0 | 0.25 | tied |" in (
        tmp_path / "benchmark.md").read_text()


def test_the_benchmark_tables_every_cell_a_column_was_played_in_with_each_verdict(study):
    benchmark = study("benchmark")
    found = [{"strategy": "intercept", "cell": "V1.0_R1.0_m10", "row": "search", "seed": None, "escape_pct": 99.0},
             {"strategy": "intercept", "cell": "V1.0_R1.0_m50", "row": "search", "seed": None, "escape_pct": 53.0},
             {"strategy": "intercept", "cell": "V1.0_R1.0_m50", "row": "mixture", "seed": 1, "escape_pct": 71.2,
              "verdict": "above"},
             {"strategy": "intercept", "cell": "V1.0_R1.0_m10", "row": "mixture", "seed": 1, "escape_pct": 98.5,
              "verdict": "tied"},
             {"strategy": "guard", "cell": "V1.0_R1.0_m50", "row": "pfm", "seed": None, "escape_pct": 80.0}]
    lines = benchmark.per_cell_table(found, "intercept")
    assert "| row (intercept) | seed | V1.0_R1.0_m10 | V1.0_R1.0_m50 |" in lines  # the cells played, in order
    assert "| search | - | 99 | 53 |" in lines and "| mixture | 1 | 98.5 = | 71.2 + |" in lines
    assert benchmark.per_cell_table(found, "guard") == []  # one cell: the target's table says it all


def _learn_back(study, tmp_path, seeds):
    """learn_back with made-up pursuers of 2 generations a seed and made-up outcomes of 4 episodes per (bank, seed,
    evader, opponent), the same for every seed: on the test bank pursuers 2 hold every evader more, on the tuning
    bank pursuers 1 do."""
    learn_back = study("learn_back")
    args = learn_back.argparse.Namespace(episodes=4, seeds=seeds, generations=2, work=tmp_path / "work",
                                         out=tmp_path / "out")
    test = {"intercept": [1, 1, 1, 0], "g1": [1, 1, 0, 0], "g2": [1, 0, 0, 0]}
    tuning = {"intercept": [1, 1, 1, 1], "g1": [1, 0, 0, 0], "g2": [1, 1, 1, 0]}
    outcomes = {}
    for seed in seeds:
        for g in (1, 2):
            folder = learn_back.pursuers_run(args, seed, g)
            folder.mkdir(parents=True)
            (folder / "model.zip").write_bytes(f"pursuers {seed} {g}".encode())
            (folder / "config.yaml").write_text(f"learn:\n  evader_model: {learn_back.ROOT}/outputs/evader\n")
        for bank, table in (("test", test), ("tuning", tuning)):
            for g in range(3):
                for name, flags in table.items():
                    outcomes[learn_back.outcome_key(bank, seed, g, name)] = {"episodes": 4, "escaped": bits(
                        [bool(f) for f in flags])}
    return learn_back, args, outcomes


def test_learn_back_chooses_the_strongest_pursuers_on_the_tuning_bank_and_reports_the_test_banks_matrix(tmp_path,
                                                                                                       study):
    learn_back, args, outcomes = _learn_back(study, tmp_path, [1])
    assert "1/evader_g0/g1" in outcomes and "tuning/1/evader_g0/g1" in outcomes
    summary = learn_back.report(args, outcomes)
    assert summary["strongest"] == {"seed": 1, "generation": 1, "mean_escape_tuning": 25.0, "mean_escape": 50.0}
    assert summary["seeds"]["1"]["tuning_mean_escape"] == {"g1": 25.0, "g2": 75.0}
    assert summary["seeds"]["1"]["matrix"]["evader_g2"] == {"intercept": 75.0, "g1": 50.0, "g2": 25.0}
    first = summary["seeds"]["1"]["generations"][0]  # evader 0: 75% against the interceptors, 50% against pursuers 1
    assert (first["generation"], first["pursuers_drop"], first["evader_gain"]) == (1, 25.0, 0.0)
    assert (args.out / "strongest" / "model.zip").read_bytes() == b"pursuers 1 1"
    assert (args.out / "strongest" / "config.yaml").read_text() == "learn:\n  evader_model: outputs/evader\n"
    assert "seed 1, generation 1, 25% mean escape there (50% on the test bank)" in (
        args.out / "learn_back.md").read_text()


def test_learn_back_breaks_a_tie_between_seeds_by_the_lower_seed_as_a_number(tmp_path, study):
    learn_back, args, outcomes = _learn_back(study, tmp_path, [10, 2])  # as strings, "10" < "2"
    assert learn_back.report(args, outcomes)["strongest"]["seed"] == 2
    assert (args.out / "strongest" / "model.zip").read_bytes() == b"pursuers 2 1"


def test_learn_back_reports_again_without_the_runs_only_where_its_committed_copy_is_the_choice(tmp_path, study):
    learn_back, args, outcomes = _learn_back(study, tmp_path, [1])
    learn_back.report(args, outcomes)
    shutil.rmtree(args.work)  # another machine: the pursuers' runs are gone, the committed results are not
    learn_back.report(args, outcomes)
    assert (args.out / "strongest" / "model.zip").read_bytes() == b"pursuers 1 1"
    (args.out / "strongest" / "model.zip").unlink()  # the choice is the committed one, but its copy is gone too
    with pytest.raises(SystemExit, match=r"learn_back: the strongest pursuers \(seed 1, generation 1\) are not on"):
        learn_back.report(args, outcomes)
    (args.out / "strongest" / "model.zip").write_bytes(b"pursuers 1 1")
    tuning_g2 = learn_back.outcome_key("tuning", 1, 0, "g2")
    outcomes[tuning_g2] = {"episodes": 4, "escaped": bits([False] * 4)}  # now pursuers 2 are the least escaped
    for g in (1, 2):
        outcomes[learn_back.outcome_key("tuning", 1, g, "g2")] = outcomes[tuning_g2]
    with pytest.raises(SystemExit, match=r"learn_back: the strongest pursuers \(seed 1, generation 2\) are not on "
                                         r"this machine .*pursuers_g2/model.zip\): train them"):
        learn_back.report(args, outcomes)


def test_the_benchmark_names_the_runs_of_another_machine_it_recorded_and_this_machines_own(tmp_path, study):
    benchmark = study("benchmark")
    args = benchmark.argparse.Namespace(seeds=[0, 1], work=tmp_path / "work", reuse=tmp_path / "reuse")
    before = {"mixture": {"0": "outputs/benchmark/runs/mixture_seed0", "1": "outputs/benchmark/runs/mixture_seed1"}}
    here = tmp_path / "work" / "runs" / "mixture_seed1"
    here.mkdir(parents=True)
    (here / "model.zip").write_bytes(b"a model")
    assert benchmark.trained_runs(args, before)["mixture"] == {  # a run outside the repository: its folder's name
        "0": "outputs/benchmark/runs/mixture_seed0", "1": "mixture_seed1"}
    assert "finetune" not in benchmark.trained_runs(args, before)  # neither here nor recorded
