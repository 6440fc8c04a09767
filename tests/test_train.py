import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from cep.runs import callbacks as callbacks_mod
from cep.runs import train as train_mod
from cep.runs.checkpoints import latest_checkpoint
from cep.runs.records import read_rows
from cep.runs.train import Interrupted, train


@pytest.mark.slow
@pytest.mark.parametrize("agent, policy", [("iac", "iac"), ("sr2l", "sr2l"), ("planner", "pfm")])
def test_the_command_line_run_writes_its_files(tmp_path, agent, policy, root):
    proc = subprocess.run([sys.executable, "-m", "cep.train", f"agent={agent}", "debug=smoke",
                           f"hydra.run.dir={tmp_path}"], cwd=root, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    ev = metrics["metrics"]
    assert ev["episodes"] == 8 and ev["escape_rate"] + ev["capture_rate"] + ev["timeout_rate"] == pytest.approx(1.0)
    assert metrics["policy"] == policy and metrics["agent"] == agent and metrics["seed"] == 0
    assert (tmp_path / "config.yaml").is_file() and (tmp_path / ".hydra" / "config.yaml").is_file()
    assert (tmp_path / "train.log").is_file()
    if agent == "planner":
        assert metrics["train"] is None and not (tmp_path / "model.zip").exists()
        return
    assert metrics["train"]["episodes"] == 3
    for name in ("model.zip", "episodes.csv", "training_curve.png"):
        assert (tmp_path / name).is_file(), name
    ckpt, state = latest_checkpoint(tmp_path)
    assert state["episodes"] == 3 and ckpt.name == str(metrics["train"]["num_timesteps"])
    for name in ("model.zip", "replay_buffer.pkl", "episodes.csv", "evals.csv", "state.json", "MANIFEST.json"):
        assert (ckpt / name).is_file(), name
    assert any((tmp_path / "tb").iterdir())
    rows = read_rows(tmp_path / "episodes.csv")
    assert [r["episode"] for r in rows] == [1, 2, 3]
    assert rows[-1]["num_timesteps"] == metrics["train"]["num_timesteps"]
    assert ("takeover_rate" in rows[0]) == (agent == "sr2l")


def _without_times(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def test_same_seed_gives_identical_metrics(tmp_path, smoke):
    a = train(smoke("seed=5"), tmp_path / "a")
    b = train(smoke("seed=5"), tmp_path / "b")
    for m in (a, b):
        m.pop("wall_s"), m.pop("model")
        m["train"].pop("wall_s"), m["train"].pop("steps_per_s"), m["train"].pop("segments_wall_s")
    assert a == b
    assert _without_times(read_rows(tmp_path / "a" / "episodes.csv")) == _without_times(
        read_rows(tmp_path / "b" / "episodes.csv"))
    train(smoke("seed=6"), tmp_path / "c")
    assert _without_times(read_rows(tmp_path / "c" / "episodes.csv")) != _without_times(
        read_rows(tmp_path / "a" / "episodes.csv"))


def test_resume_continues_the_step_and_episode_count(tmp_path, smoke):
    first = train(smoke("train.episodes=2"), tmp_path)
    steps_after_two = first["train"]["num_timesteps"]
    rows_two = read_rows(tmp_path / "episodes.csv")
    second = train(smoke("train.episodes=4"), tmp_path)  # the same folder: its checkpoint is picked up
    assert second["train"]["resumed"] and second["train"]["episodes"] == 4
    assert second["train"]["num_timesteps"] > steps_after_two
    rows = read_rows(tmp_path / "episodes.csv")
    assert [r["episode"] for r in rows] == [1, 2, 3, 4]
    assert _without_times(rows[:2]) == _without_times(rows_two)
    assert rows[2]["num_timesteps"] > steps_after_two
    ckpt, state = latest_checkpoint(tmp_path)
    assert ckpt.name == str(second["train"]["num_timesteps"])
    assert (state["episodes"], state["num_timesteps"]) == (4, second["train"]["num_timesteps"])
    # the wall time is the total over both segments, each kept
    segments = second["train"]["segments_wall_s"]
    assert len(segments) == 2 and segments[0] == first["train"]["wall_s"]
    assert second["train"]["wall_s"] == pytest.approx(sum(segments), abs=0.02) and state["segments_wall_s"] == segments


@pytest.mark.slow
def test_resume_from_the_command_line_appends_to_the_runs_own_log(tmp_path, root):
    run = tmp_path / "run"
    base = [sys.executable, "-m", "cep.train", "debug=smoke", "train.episodes=2", f"hydra.run.dir={run}"]
    assert subprocess.run(base, cwd=tmp_path, capture_output=True, timeout=300).returncode == 0
    first_log = (run / "train.log").read_text()
    first = json.loads((run / "metrics.json").read_text())["train"]
    proc = subprocess.run([sys.executable, "-m", "cep.train", f"resume={run}", "train.episodes=3"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no new output folder
    log = (run / "train.log").read_text()
    assert log.startswith(first_log) and "resuming" in log[len(first_log):]
    assert latest_checkpoint(run)[1]["episodes"] == 3
    train = json.loads((run / "metrics.json").read_text())["train"]
    assert train["resumed"] and train["segments_wall_s"][0] == first["wall_s"] and len(train["segments_wall_s"]) == 2
    assert train["wall_s"] == pytest.approx(sum(train["segments_wall_s"]), abs=0.02)
    assert (run / ".hydra" / "config.yaml").is_file() and list((run / ".hydra").glob("resume_*/overrides.yaml"))
    bad = subprocess.run([sys.executable, "-m", "cep.train", f"resume={tmp_path / 'nowhere'}"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "not a cep run folder" in bad.stderr
    assert bad.stderr.count("not a cep run folder") == 1  # said once
    assert not (tmp_path / "outputs").exists()  # refused before Hydra made a folder


def test_ctrl_c_saves_a_checkpoint_that_resumes(tmp_path, monkeypatch, smoke):
    class Interrupting(callbacks_mod.EpisodeLogger):
        def end_episode(self, info):
            super().end_episode(info)
            if len(self.rows) == 2:
                raise KeyboardInterrupt

    monkeypatch.setattr(train_mod, "EpisodeLogger", Interrupting)
    with pytest.raises(Interrupted, match="resume="):
        train(smoke("train.episodes=5", "train.checkpoint_every=0"), tmp_path)
    _, state = latest_checkpoint(tmp_path)
    assert state["episodes"] == 2 and state["num_timesteps"] > 0
    monkeypatch.undo()
    done = train(smoke("train.episodes=3"), tmp_path)
    assert done["train"]["episodes"] == 3 and done["train"]["num_timesteps"] > state["num_timesteps"]


@pytest.mark.parametrize("signame, said, code", [("SIGTERM", r"terminated \(SIGTERM\)", 143),
                                                  ("SIGINT", "interrupted", 130)])
def test_sigterm_and_ctrl_c_save_a_checkpoint_say_how_to_resume_and_leave_the_handler_as_it_was(
        tmp_path, monkeypatch, smoke, signame, said, code):
    import os
    import signal

    class Terminating(callbacks_mod.EpisodeLogger):
        def end_episode(self, info):
            super().end_episode(info)
            if len(self.rows) == 2:
                os.kill(os.getpid(), getattr(signal, signame))  # SLURM's SIGTERM before a preemption, or Ctrl-C

    before = signal.getsignal(signal.SIGTERM)
    # Ctrl-C as a terminal's Python process has it (a test worker's inherited SIGINT disposition may differ)
    worker_sigint = signal.signal(signal.SIGINT, signal.default_int_handler)
    monkeypatch.setattr(train_mod, "EpisodeLogger", Terminating)
    with pytest.raises(Interrupted, match=rf"^{said} after 2 episodes; checkpoint saved. Continue "
                                          rf"with: python -m cep.train resume={tmp_path}$") as stopped:
        train(smoke("train.episodes=5", "train.checkpoint_every=0"), tmp_path)
    assert stopped.value.exit_code == code and signal.getsignal(signal.SIGTERM) is before
    _, state = latest_checkpoint(tmp_path)
    assert state["episodes"] == 2
    monkeypatch.undo()
    assert train(smoke("train.episodes=3"), tmp_path)["train"]["episodes"] == 3
    signal.signal(signal.SIGINT, worker_sigint)


@pytest.mark.slow
def test_joblib_multirun_of_two_agents_and_two_seeds(tmp_path, root):
    proc = subprocess.run([sys.executable, "-m", "cep.train", "-m", "hydra/launcher=joblib", "seed=0,1",
                           "agent=iac,sr2l", "debug=smoke", f"hydra.sweep.dir={tmp_path}"],
                          cwd=root, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    metrics = sorted(tmp_path.glob("*/metrics.json"))
    assert len(metrics) == 4
    runs = {(m["agent"], m["seed"]) for m in (json.loads(p.read_text()) for p in metrics)}
    assert runs == {("iac", 0), ("iac", 1), ("sr2l", 0), ("sr2l", 1)}


def test_evaluations_during_training_use_the_actor_alone(tmp_path, smoke):
    from cep.agents.policies import load_policy
    from cep.runs.episodes import run_episodes, seed_bank
    from cep.runs.evaluate import summarise

    cfg = smoke("train.eval_every=3", "train.eval_episodes=6")
    train(cfg, tmp_path)
    evals = read_rows(tmp_path / "evals.csv")
    assert [e["episode"] for e in evals] == [3]
    # the same seeds, played again by the saved actor on its own, give the same figures
    policy = load_policy(tmp_path, "actor")
    again = summarise(run_episodes(cfg.env_kwargs(), policy, seed_bank(cfg.eval.first_seed, 6)))
    for key in ("escape_rate", "capture_rate", "timeout_rate", "mean_reward_per_step"):
        assert evals[0][key] == pytest.approx(again[key], abs=1e-12)


def test_checkpoints_hold_every_transition_of_their_steps(tmp_path, monkeypatch, smoke):
    seen = []
    original = train_mod.save_checkpoint

    def recording(model, run_dir, rows, *args):
        seen.append((model.replay_buffer.pos, int(model.num_timesteps), len(rows)))
        return original(model, run_dir, rows, *args)

    monkeypatch.setattr(train_mod, "save_checkpoint", recording)
    train(smoke("train.episodes=3", "train.checkpoint_every=2"), tmp_path)
    assert [s[2] for s in seen] == [2, 3]  # the mid-run checkpoint, then the final one
    for pos, steps, _ in seen:
        assert pos == steps  # one env, no wrap-around: one buffer row per env step


def test_train_cells_table1_v1_draws_only_the_cells_where_pursuers_are_as_fast_as_the_evader(smoke):
    from cep.runs.train import make_vec_env, training_cells

    assert training_cells(smoke()) == []
    assert len(training_cells(smoke("train.cells=table1"))) == 25
    cfg = smoke("train.cells=table1_v1")
    assert training_cells(cfg) == [(1.0, r, m) for r in (1.0, 2.0) for m in (10, 20, 30, 40, 50)]
    mixture = make_vec_env(cfg, cfg.env_kwargs()).envs[0].env.env  # inside the Monitor and the training starts
    evader_speed = cfg.env.evader_max_speed
    assert sorted((c.unwrapped.n_pursuers, c.unwrapped.evader_sensing_radius / cfg.env.pursuer_sensing_radius)
                  for c in mixture.cells) == sorted((m, r) for r in (1.0, 2.0) for m in (10, 20, 30, 40, 50))
    assert {c.unwrapped.pursuer_speed_range[1] for c in mixture.cells} == {evader_speed}


def test_a_long_horizon_run_trains_on_table_cells_with_the_horizon_penalty(tmp_path, smoke):
    cfg = smoke("experiment=study/long_horizon", "train.episodes=4", "agent.sac.n_steps=3")
    assert (cfg.agent.sac.gamma, cfg.agent.scaffold.reward, cfg.train.capture_penalty, cfg.train.cells) == \
        (0.95, "env", "horizon", "table1")
    metrics = train(cfg, tmp_path)
    assert metrics["train"]["episodes"] == 4 and metrics["policy"] == "sr2l"
    from stable_baselines3.common.buffers import NStepReplayBuffer

    from cep.runs.train import build_model, make_vec_env

    venv = make_vec_env(cfg, cfg.env_kwargs())
    model = build_model(cfg, venv)
    assert isinstance(model.replay_buffer, NStepReplayBuffer) and model.replay_buffer.n_steps == 3
    pursuers = set()
    for _ in range(12):  # the cell mixture changes the pursuer count between episodes
        venv.reset()
        pursuers.add(venv.envs[0].unwrapped.n_pursuers)
    assert len(pursuers) > 1 and pursuers <= {10, 20, 30, 40, 50}


def test_a_full_disk_at_a_checkpoint_ends_in_one_line_naming_the_path_and_the_checkpoint_to_resume(tmp_path,
                                                                                                  monkeypatch, smoke):
    import errno

    real, calls = train_mod.save_checkpoint, []

    def full_disk(model, run_dir, *args, **kwargs):
        calls.append(run_dir)
        if len(calls) == 2:  # the second checkpoint finds the disk full
            raise OSError(errno.ENOSPC, "No space left on device", str(run_dir / "checkpoints" / "next"))
        return real(model, run_dir, *args, **kwargs)

    monkeypatch.setattr(train_mod, "save_checkpoint", full_disk)
    with pytest.raises(Interrupted) as stopped:
        train(smoke("train.episodes=4", "train.checkpoint_every=1"), tmp_path)
    kept, state = latest_checkpoint(tmp_path)
    assert str(stopped.value) == (f"could not write {tmp_path / 'checkpoints' / 'next'}: No space left on device; the "
                                  f"last complete checkpoint, {kept}, is kept. Continue with: python -m cep.train "
                                  f"resume={tmp_path}")
    assert stopped.value.exit_code == 1 and state["episodes"] == 1
    monkeypatch.undo()
    assert train(smoke("train.episodes=4"), tmp_path)["train"]["episodes"] == 4


def _submitit_task(folder: Path) -> int | None:
    """The pid of the task process submitit's local executor runs for a job under ``folder`` (Linux)."""
    for proc in Path("/proc").iterdir():
        try:
            environ = (proc / "environ").read_bytes().split(b"\0")
        except (OSError, ValueError):
            continue
        command = next((e for e in environ if e.startswith(b"SUBMITIT_LOCAL_COMMAND=")), b"")
        if b"SUBMITIT_LOCAL_GLOBALID=0" in environ and str(folder).encode() in command:
            return int(proc.name)
    return None


@pytest.mark.slow
def test_a_job_the_cluster_preempts_saves_a_checkpoint_is_requeued_and_resumes_by_itself(tmp_path, root):
    """On the submitit launcher (its local executor here, SLURM's signal USR2 sent by hand, as SLURM sends it before a
    preemption): the training checkpoints, submitit requeues the job, and the job resumes and finishes the budget."""
    import os
    import signal
    import time

    from cep.runs.config import ConfigError

    cmd = [sys.executable, "-m", "cep.train", "-m", "hydra/launcher=local_cluster", "debug=smoke",
           "train.episodes=12", "train.checkpoint_every=1", f"hydra.sweep.dir={tmp_path}"]
    proc = subprocess.Popen(cmd, cwd=root, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline, episodes = time.time() + 300, 0
    while episodes < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
        try:
            run = next(p for p in tmp_path.iterdir() if p.name.startswith("0_"))  # the sweep's one job
            episodes = latest_checkpoint(run)[1]["episodes"]
        except (StopIteration, ConfigError):
            pass
    task = _submitit_task(tmp_path)
    assert episodes >= 2 and task, proc.communicate()[0][-3000:]
    os.kill(task, signal.SIGUSR2)
    out = proc.communicate(timeout=600)[0]
    assert proc.returncode == 0, out[-3000:]
    log = (run / "train.log").read_text()
    stopped = int(re.search(r"stopped by the cluster after (\d+) episodes", log).group(1))
    assert f"resuming {run} at {stopped} episodes" in log and 2 <= stopped < 12
    assert json.loads((run / "metrics.json").read_text())["train"]["episodes"] == 12


@pytest.mark.parametrize("where", ["write_episodes", "copy_file"])  # the episode record, the final model
def test_a_read_only_run_folder_after_training_ends_in_one_line_and_resume_finishes_the_run(tmp_path, monkeypatch,
                                                                                             smoke, where):
    import errno

    def read_only(*args, **kwargs):  # root ignores file modes, so the fault is injected as the OS would raise it
        raise OSError(errno.EROFS, "Read-only file system", str(tmp_path / "model.zip"))

    monkeypatch.setattr(train_mod, where, read_only)
    with pytest.raises(Interrupted) as stopped:
        train(smoke("train.episodes=2"), tmp_path)
    kept, state = latest_checkpoint(tmp_path)
    assert str(stopped.value) == (f"could not write {tmp_path / 'model.zip'}: Read-only file system; the last "
                                  f"complete checkpoint, {kept}, is kept. Continue with: python -m cep.train "
                                  f"resume={tmp_path}") and state["episodes"] == 2
    monkeypatch.undo()
    assert train(smoke("train.episodes=2"), tmp_path)["train"]["episodes"] == 2


def test_a_run_folder_whose_parent_is_a_file_ends_in_one_line(tmp_path, smoke):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(Interrupted, match=r"^could not write .*a_file/run: Not a directory; no complete checkpoint "
                                          r"was written yet: the run starts again$"):
        train(smoke("train.episodes=2"), tmp_path / "a_file" / "run")
