import threading

import pytest

from cep.runs.scheduler import Step, run_steps


class Recorder:
    """A ``run`` that logs each command's start and end; a command in ``fail`` raises."""

    def __init__(self, fail=(), barrier=None):
        self.events, self.lock, self.fail, self.barrier = [], threading.Lock(), set(fail), barrier
        self.running = self.most_running = 0

    def __call__(self, command):
        name = command[0]
        with self.lock:
            self.events.append(("start", name))
            self.running += 1
            self.most_running = max(self.most_running, self.running)
        if self.barrier is not None and name in ("a", "b"):
            self.barrier.wait(timeout=10)  # raises BrokenBarrierError unless a and b run at the same time
        with self.lock:
            self.running -= 1
            self.events.append(("end", name))
        if name in self.fail:
            raise RuntimeError(f"{name} failed")
        return float(len(name))


def test_one_job_runs_the_first_ready_step_in_list_order():
    steps = [Step("x", ["x"]), Step("yy", ["yy"], after=("x",)), Step("z", ["z"]), Step("w", ["w"], after=("yy",))]
    run = Recorder()
    assert run_steps(steps, 1, run) == {"x": 1.0, "yy": 2.0, "z": 1.0, "w": 1.0}
    assert [name for kind, name in run.events if kind == "start"] == ["x", "yy", "z", "w"]


def test_two_jobs_overlap_and_a_step_waits_for_what_it_needs():
    steps = [Step("a", ["a"]), Step("b", ["b"]), Step("c", ["c"], after=("a", "b")), Step("d", ["d"], after=("c",))]
    run = Recorder(barrier=threading.Barrier(2))
    run_steps(steps, 2, run)
    events = run.events
    assert run.most_running == 2
    assert events.index(("start", "c")) > max(events.index(("end", "a")), events.index(("end", "b")))
    assert events.index(("start", "d")) > events.index(("end", "c"))


def test_a_failure_is_raised_and_nothing_starts_after_it():
    steps = [Step("a", ["a"]), Step("b", ["b"], after=("a",)), Step("c", ["c"])]
    run = Recorder(fail={"a"})
    with pytest.raises(RuntimeError, match="a failed"):
        run_steps(steps, 1, run)
    assert run.events == [("start", "a"), ("end", "a")]


@pytest.mark.parametrize("steps, jobs, message", [
    ([Step("a", ["a"]), Step("a", ["b"])], 1, r"step names repeat: \['a'\]"),
    ([Step("a", ["a"], after=("b",))], 1, r"steps depend on no listed step: \['b'\]"),
    ([Step("a", ["a"])], 0, "jobs=0: must be at least 1"),
    ([Step("a", ["a"], after=("b",)), Step("b", ["b"], after=("a",))], 2, r"steps wait on each other: \['a', 'b'\]"),
])
def test_bad_steps_are_refused_by_name(steps, jobs, message):
    run = Recorder()
    with pytest.raises(ValueError, match=message):
        run_steps(steps, jobs, run)
    assert run.events == []


def test_the_reproduction_sweeps_each_policy_after_its_own_training_only(root, tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("reproduce", root / "scripts" / "reproduce.py")
    reproduce = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reproduce)
    args = reproduce.argument_parser().parse_args(["--seeds", "0", "--actor-seeds", "0", "1", "--episodes", "7"])
    runs = reproduce.training_runs(args, tmp_path)
    steps = reproduce.reproduction_steps(args, runs, reproduce.evaluated_policies(args, runs), tmp_path, tmp_path)
    needs = {step.name: step.after for step in steps}
    assert needs == {
        "train_actor_alone_seed0": (), "train_actor_alone_seed1": (), "train_sr2l_seed0": (), "train_sr2l_seed1": (),
        "train_iac_seed0": (), "train_iac_1000_seed0": (),
        "table1_sr2l_seed0": ("train_sr2l_seed0",), "table1_sr2l_seed1": ("train_sr2l_seed1",),
        "table1_iac_seed0": ("train_iac_seed0",), "table1_iac_1000_seed0": ("train_iac_1000_seed0",),
        "table1_sr2l_actor_seed0": ("train_sr2l_seed0",), "table1_sr2l_actor_seed1": ("train_sr2l_seed1",),
        "table1_actor_alone_seed0": ("train_actor_alone_seed0",),
        "table1_actor_alone_seed1": ("train_actor_alone_seed1",),
        "table1_pfm": (), "generalisation_sr2l": ("train_sr2l_seed0",), "generalisation_pfm": (),
        "episode_figures": ("train_sr2l_seed0",)}
    # the longest trainings first; the slowest sweeps first among those ready at once
    assert [s.name for s in steps][:3] == ["train_iac_1000_seed0", "train_actor_alone_seed0", "train_actor_alone_seed1"]
    assert [s.name for s in steps if s.name.endswith("seed0") and s.name.startswith("table1")] == [
        "table1_sr2l_seed0", "table1_iac_1000_seed0", "table1_iac_seed0", "table1_actor_alone_seed0",
        "table1_sr2l_actor_seed0"]
    commands = {s.name: s.command for s in steps}
    for name, command in commands.items():
        if name.startswith(("table1", "generalisation")):  # on the test bank, every cell in one process
            assert {"hydra/launcher=basic", "eval.episodes=7", "eval.bank=test"} <= set(command), name
        if name.startswith("train"):  # the actor alone watched on the test bank; nothing else changed
            assert {"train.eval_every=5", "train.eval_episodes=100", "eval.bank=test"} <= set(command), name
    assert f"model={runs['iac', 0]}" in commands["table1_iac_seed0"]
    assert "train.episodes=1000" in commands["train_iac_1000_seed0"]
    assert not any(c.startswith("train.episodes") for c in commands["train_iac_seed0"])
    assert "experiment=study/actor_alone" in commands["train_actor_alone_seed1"]
    assert "agent=planner" in commands["table1_pfm"] and "sweep=table1" in commands["table1_pfm"]


def test_a_reused_policy_is_neither_trained_nor_evaluated_again(root, tmp_path):
    import importlib.util

    spec = importlib.util.spec_from_file_location("reproduce", root / "scripts" / "reproduce.py")
    reproduce = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reproduce)
    args = reproduce.argument_parser().parse_args(["--seeds", "0", "--actor-seeds", "0", "1", "--no-iac",
                                                   "--reuse", "actor_alone:1", "--reuse", "sr2l_actor:1"])
    args.reuse = set(args.reuse)
    runs = reproduce.training_runs(args, tmp_path)
    policies = reproduce.evaluated_policies(args, runs)
    assert set(runs) == {("sr2l", 0), ("sr2l", 1), ("actor_alone", 0)}  # sr2l seed 1 is still deployed
    assert ("actor_alone", 1) not in policies and ("sr2l_actor", 1) not in policies and ("sr2l", 1) in policies
    with pytest.raises(SystemExit, match="actor_alone:1"):  # no earlier table to take it from
        reproduce.reused_rows(args, tmp_path / "table1.csv")
    kept = reproduce.reused_rows(args, root / "results" / "paper" / "table1.csv")  # 25 cells each, as written
    assert len(kept) == 50 and {(r["agent"], r["seed"]) for r in kept} == {("actor_alone", 1), ("sr2l_actor", 1)}
    assert all(r["vs_pfm"] in ("above", "tied", "below") and r["episodes"] == 1000 for r in kept)
    with pytest.raises(SystemExit):
        reproduce.argument_parser().parse_args(["--reuse", "nonsense:1"])
