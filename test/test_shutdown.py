"""Every way a training run is stopped ends in a saved checkpoint, a one-line
message and an exit within seconds, with no process of the run left behind.

Each run is a real `curinav train` in a session of its own (``setsid``), so
signals can go to its coordinator alone or to its whole process group, as
``timeout``, systemd and batch schedulers send them. No timing assertions
beyond generous bounds on "it ended at all".
"""

from __future__ import annotations

import fcntl
import os
import pty
import random
import select
import signal
import subprocess
import sys
import termios
import time
from dataclasses import fields
from pathlib import Path

import pytest
import torch
from conftest import box, write_map

from curinav_ros.learning.train.shared import build_shared
from curinav_ros.learning.train.trainer import Trainer
from curinav_ros.model.checkpoint import load_checkpoint
from curinav_ros.model.config import TrainConfig

EXIT_WITHIN_S = 30.0  # the shutdown itself is bounded by ~7 s (processes.stop_children)
GONE_WITHIN_S = 20.0  # children poll their parent between rollouts (seconds apart at load 4+)


@pytest.fixture(scope="module")
def box_map(tmp_path_factory) -> Path:
    return write_map(
        tmp_path_factory.mktemp("box"), box(2.4, 2.4, wall_m=0.04, resolution=0.02), 0.02, name="box"
    )


def write_config(
    path: Path,
    box_map: Path,
    checkpoint_interval_s: float = 3600.0,
    eval_interval_s: float = 1.0,
    eval_every_steps: int = 400,
) -> Path:
    """A run that trains until stopped, validating every ``eval_every_steps`` env steps (0:
    every ``eval_interval_s`` s)."""
    path.write_text(
        "variant: shutdown_test\n"
        "a3c: {lr: 1.0e-3, rollout_steps: 10}\n"
        f"run: {{map: '{box_map}', workers: 2, robots_per_worker: 2, total_env_steps: 1000000000,"
        f" eval_interval_s: {eval_interval_s}, eval_interval_env_steps: {eval_every_steps}, eval_episodes: 4,"
        f" checkpoint_interval_s: {checkpoint_interval_s}}}\n"
    )
    return path


class Run:
    """`curinav train` in its own session; the coordinator is the session leader."""

    def __init__(
        self, out: Path, config: Path, resume: bool = False, tty: bool = False, nohup: bool = False
    ) -> None:
        self.out = out
        cmd = [sys.executable, "-m", "curinav_ros.cli.main", "train", "--out", str(out)]
        cmd += ["--resume"] if resume else ["--config", str(config)]
        self.master = None
        if tty:  # a terminal of its own: closing it hangs up the session (SIGHUP)
            self.master, slave = pty.openpty()
            self.proc = subprocess.Popen(
                cmd,
                stdin=slave,
                stdout=slave,
                stderr=slave,
                start_new_session=True,
                preexec_fn=_as_terminal_session,
            )
            os.close(slave)
        else:
            self.proc = subprocess.Popen(
                cmd,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
                start_new_session=True,
                preexec_fn=_as_nohup_background if nohup else _as_foreground,
            )
        self.sid = self.proc.pid

    def _drain_tty(self) -> None:
        while self.master is not None and select.select([self.master], [], [], 0)[0]:
            try:
                os.read(self.master, 65536)
            except OSError:
                return

    def wait_until_evaluated(self, rows: int = 1, timeout: float = 180.0) -> None:
        """Running for real: every child up, the evaluator has reported ``rows`` times, the
        last after the workers trained (on a loaded machine the first evaluation can come
        before their first step, and the tests then check a checkpoint that trained)."""
        progress = self.out / "progress.csv"
        end = time.monotonic() + timeout

        def trained() -> bool:
            return len(progress.read_text().splitlines()) > rows and _last_env_steps(progress) > 0

        while not (progress.is_file() and trained()):
            self._drain_tty()
            assert self.proc.poll() is None, self.finish()[1]
            assert time.monotonic() < end, "the run never reported an evaluation"
            time.sleep(0.2)

    def children(self) -> list[int]:
        """The run's worker and evaluator processes (not the fork server, not the
        resource tracker)."""
        return trainer_children(self.sid)

    def finish(self) -> tuple[int, str]:
        try:
            if self.master is not None:
                code = self.proc.wait(timeout=EXIT_WITHIN_S)
                return code, ""
            output, _ = self.proc.communicate(timeout=EXIT_WITHIN_S)
            return self.proc.returncode, output
        finally:
            self.kill()

    def kill(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.sid, signal.SIGKILL)
            self.proc.wait()

    def left_behind(self) -> list[str]:
        """Live processes of the run's session (pid and command line), GONE_WITHIN_S after
        it ended."""
        end = time.monotonic() + GONE_WITHIN_S
        while (pids := session_pids(self.sid)) and time.monotonic() < end:
            time.sleep(0.2)
        return [f"{pid}: {cmdline(pid)}" for pid in pids]


def _as_foreground() -> None:
    """A run started from a shell prompt, whatever this test process inherited
    (CI may itself run under nohup, which would leave SIGHUP ignored)."""
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _as_terminal_session() -> None:
    """The pty just opened becomes the session's controlling terminal."""
    _as_foreground()
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)


def _as_nohup_background() -> None:
    """What `nohup cmd &` does: SIGHUP ignored (nohup), SIGINT ignored (&)."""
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def session_pids(sid: int) -> list[int]:
    """Live (not zombie) processes whose session is ``sid``."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        after_name = stat.rsplit(")", 1)[1].split()
        state, session = after_name[0], int(after_name[3])
        if session == sid and state != "Z":
            pids.append(int(entry.name))
    return pids


def trainer_children(sid: int) -> list[int]:
    """Workers and evaluators of the run in session ``sid``: what its fork
    server forked (the server's own parent is the coordinator)."""
    servers = {p for p in session_pids(sid) if "multiprocessing.forkserver" in cmdline(p)}
    return sorted(p for p in servers if parent_pid(p) in servers)


def parent_pid(pid: int) -> int:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, ValueError, IndexError):
        return -1


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def run_log(out: Path) -> str:
    return (out / "run.log").read_text()


def check_resumable(out: Path, run_it: bool, extra_steps: int = 200) -> None:
    """The checkpoint loads and a resumed run starts from it (weights, both
    optimizers, counters); with ``run_it`` the resumed run also trains
    ``extra_steps`` more env steps in-process and stops on its own."""
    before = load_checkpoint(out / "checkpoint.pt")["counters"]
    assert before["env_steps"] > 0 and before["updates"] > 0
    trainer = Trainer.resume(out, total_env_steps=before["env_steps"] + extra_steps)
    assert trainer.shared.total("updates") == before["updates"]
    assert trainer.config.variant == "shutdown_test"  # the run's own config, not the one passed
    if not run_it:
        return
    assert trainer.run(progress=False) == 0
    after = load_checkpoint(out / "checkpoint.pt")["counters"]
    assert after["env_steps"] >= before["env_steps"] + extra_steps
    assert after["starts"] == before["starts"] + 1


SIGNAL_CASES = [
    # (signal, to the whole group?); one handler takes all three signals, so each
    # signal and each way of sending it is covered once. SIGHUP to the group is
    # test_terminal_closed_saves_and_exits (the kernel hangs up a closed terminal).
    (signal.SIGINT, True),  # Ctrl-C at the terminal
    (signal.SIGTERM, False),  # `kill PID` of the coordinator alone
    (signal.SIGTERM, True),  # `timeout`, systemd's KillMode=control-group, batch schedulers
]


@pytest.mark.parametrize("sig, group", SIGNAL_CASES, ids=lambda v: getattr(v, "name", str(v)))
def test_stop_signal_saves_and_exits(box_map, tmp_path, sig, group):
    out = tmp_path / "run"
    run = Run(out, write_config(tmp_path / "cfg.yaml", box_map))
    try:
        run.wait_until_evaluated()
        (os.killpg if group else os.kill)(run.sid, sig)
        code, output = run.finish()
    finally:
        run.kill()
    assert code == 128 + sig, output
    name = signal.Signals(sig).name
    assert f"interrupted by {name}" in output and "--resume" in output, output
    assert f"interrupted by {name}" in run_log(out)
    assert run.left_behind() == []
    check_resumable(out, run_it=group and sig == signal.SIGTERM)


def test_terminal_closed_saves_and_exits(box_map, tmp_path):
    """No nohup, the terminal goes away: the kernel hangs up the session (SIGHUP to
    the foreground group) and further writes to the terminal fail with EIO."""
    out = tmp_path / "run"
    run = Run(out, write_config(tmp_path / "cfg.yaml", box_map), tty=True)
    try:
        run.wait_until_evaluated()
        os.close(run.master)
        run.master = None
        code = run.proc.wait(timeout=EXIT_WITHIN_S)
    finally:
        run.kill()
    assert code == 128 + signal.SIGHUP
    assert "interrupted by SIGHUP" in run_log(out)
    assert run.left_behind() == []
    check_resumable(out, run_it=False)


@pytest.mark.parametrize("victim", ["worker", "evaluator"])
def test_dead_child_ends_the_run_with_a_saved_checkpoint(box_map, tmp_path, victim):
    # checkpoint_interval_s 0: the coordinator saves on every pass of its loop,
    # so the kill often lands while it is writing a checkpoint.
    out = tmp_path / "run"
    run = Run(out, write_config(tmp_path / "cfg.yaml", box_map, checkpoint_interval_s=0.0))
    try:
        run.wait_until_evaluated()
        children = run.children()
        assert len(children) == 3, children  # two workers, then the evaluator
        os.kill(children[0] if victim == "worker" else children[-1], signal.SIGKILL)
        code, output = run.finish()
    finally:
        run.kill()
    assert code == 1, output
    who = "worker 0" if victim == "worker" else "evaluator"
    assert f"{who} died (killed by SIGKILL)" in output, output
    assert "--resume" in output
    assert run.left_behind() == []
    check_resumable(out, run_it=False)


def test_children_end_soon_after_the_coordinator_is_killed(box_map, tmp_path):
    """SIGKILL of the coordinator alone: nothing tells the children, yet every
    worker and the evaluator (here asleep in a 60 s interval) exit within
    GONE_WITHIN_S."""
    out = tmp_path / "run"
    run = Run(out, write_config(tmp_path / "cfg.yaml", box_map, eval_interval_s=60.0, eval_every_steps=0))
    try:
        end = time.monotonic() + 120
        while len(run.children()) < 3 or not (out / "config.yaml").is_file():
            assert run.proc.poll() is None and time.monotonic() < end, "the run never started its children"
            time.sleep(0.2)
        time.sleep(3.0)  # the workers are training, the evaluator sleeps
        os.kill(run.sid, signal.SIGKILL)
        run.proc.wait(timeout=EXIT_WITHIN_S)
        assert run.left_behind() == []
    finally:
        run.kill()
        for pid in session_pids(run.sid):
            os.kill(pid, signal.SIGKILL)


def _last_env_steps(progress: Path) -> int:
    lines = progress.read_text().splitlines()
    return int(lines[-1].split(",")[0]) if len(lines) > 1 else 0


def test_sigkill_of_the_whole_run_at_random_moments_leaves_a_loadable_checkpoint(box_map, tmp_path):
    """checkpoint_interval_s 0: the coordinator rewrites checkpoint.pt on every
    pass of its loop, so SIGKILL of the whole group at a random moment often
    lands inside a write. The checkpoint on disk still loads every time (temp
    file + rename), and the next start resumes from it."""
    rng = random.Random(20261214)
    out = tmp_path / "run"
    cfg = write_config(tmp_path / "cfg.yaml", box_map, checkpoint_interval_s=0.0)
    steps = [0]
    progress = out / "progress.csv"
    for attempt in range(3):
        # progress.csv can run ahead of the checkpoint (a kill between a row and the save)
        before = max(steps[-1], _last_env_steps(progress) if progress.is_file() else 0)
        run = Run(out, cfg, resume=attempt > 0)
        try:
            # This start is training and saving: an evaluation reports more env steps
            # than the last checkpoint and every earlier row held (the first ones may
            # come while the workers still start up).
            end = time.monotonic() + 180.0
            while not (progress.is_file() and _last_env_steps(progress) > before):
                assert run.proc.poll() is None, run.finish()[1]
                assert time.monotonic() < end, "this start never trained"
                time.sleep(0.2)
            time.sleep(rng.uniform(0.0, 1.5))
            os.killpg(run.sid, signal.SIGKILL)
            run.proc.wait(timeout=EXIT_WITHIN_S)
        finally:
            run.kill()
        data = load_checkpoint(out / "checkpoint.pt")  # raises CheckpointError if torn
        steps.append(data["counters"]["env_steps"])
        assert data["optim_actor_critic"]["state"]
    assert steps == sorted(steps) and steps[-1] > steps[1]  # each start went on from the last


def test_group_signal_while_children_start(box_map, tmp_path):
    """SIGTERM to the group while the workers are still importing torch: they
    cannot die of it (signals are blocked until they ignore them)."""
    out = tmp_path / "run"
    run = Run(out, write_config(tmp_path / "cfg.yaml", box_map))
    try:
        end = time.monotonic() + 120
        while len(run.children()) < 3:
            assert run.proc.poll() is None and time.monotonic() < end
            time.sleep(0.02)
        os.killpg(run.sid, signal.SIGTERM)
        code, output = run.finish()
    finally:
        run.kill()
    assert code == 128 + signal.SIGTERM, output
    assert "interrupted by SIGTERM" in output
    assert "died" not in output, output  # no child died of the signal
    assert load_checkpoint(out / "checkpoint.pt")["counters"]["starts"] == 1
    assert run.left_behind() == []


def test_nothing_shared_with_the_children_has_a_lock(box_map):
    """A child killed while holding a lock would block whoever waits for it next
    (the coordinator's save or exit): so the shared state holds none."""
    import multiprocessing.synchronize as mp_sync

    shared = build_shared(TrainConfig.from_dict({"run": {"map": str(box_map)}}))
    for f in fields(shared):
        value = getattr(shared, f.name)
        assert not isinstance(value, mp_sync.SemLock | mp_sync.Condition | mp_sync.Event), f.name
        assert not hasattr(value, "get_lock"), f.name  # mp.Value / mp.Array
        if isinstance(value, torch.Tensor):
            assert value.is_shared(), f.name


def test_nohup_background_run_survives_hangup_and_stops_on_sigint(box_map, tmp_path):
    """`nohup curinav train ... &`: a hangup must not end the run (that is what
    nohup asks for), while `kill -INT` still stops it cleanly."""
    out = tmp_path / "run"
    run = Run(out, write_config(tmp_path / "cfg.yaml", box_map), nohup=True)
    try:
        run.wait_until_evaluated()
        rows = len((out / "progress.csv").read_text().splitlines())
        os.killpg(run.sid, signal.SIGHUP)
        run.wait_until_evaluated(rows=rows + 2)  # still training and evaluating after the hangup
        assert len(run.children()) == 3
        os.kill(run.sid, signal.SIGINT)
        code, output = run.finish()
    finally:
        run.kill()
    assert code == 128 + signal.SIGINT, output
    assert "interrupted by SIGINT" in output
    assert run.left_behind() == []
    check_resumable(out, run_it=False)


def _start_cli(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "curinav_ros.cli.main", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        cwd=cwd,
    )


def _read_until(proc: subprocess.Popen, text: str, timeout: float) -> str:
    """The output of ``proc`` up to and including the first line holding ``text`` (asserts it
    comes within ``timeout`` s, before the process ends)."""
    assert proc.stdout is not None
    fd = proc.stdout.fileno()  # read unbuffered, so communicate() later misses nothing
    seen = b""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if select.select([fd], [], [], 0.5)[0]:
            chunk = os.read(fd, 65536)
            if not chunk:
                break
            seen += chunk
            if text.encode() in seen:
                return seen.decode()
    raise AssertionError(f"no line with {text!r} within {timeout} s: {seen.decode()}")


def _stop_group(proc: subprocess.Popen, sig: int = signal.SIGTERM) -> tuple[int, str]:
    try:
        os.killpg(proc.pid, sig)
        output, _ = proc.communicate(timeout=EXIT_WITHIN_S)
        return proc.returncode, output
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_bench_train_stopped_by_group_signal_leaves_no_workers(box_map, tmp_path):
    proc = _start_cli(
        "bench", "train", "--config", str(write_config(tmp_path / "cfg.yaml", box_map)),
        "--settings", "2x2", "--seconds", "600", "--warmup", "0", cwd=tmp_path,
    )  # fmt: skip
    end = time.monotonic() + 120
    while len(trainer_children(proc.pid)) < 2:
        assert proc.poll() is None and time.monotonic() < end
        time.sleep(0.1)
    time.sleep(2.0)  # the workers are past their start-up, into the measurement
    code, output = _stop_group(proc)
    assert code == 128 + signal.SIGTERM, output
    assert "curinav bench: interrupted by SIGTERM" in output, output
    gone = time.monotonic() + GONE_WITHIN_S
    while session_pids(proc.pid) and time.monotonic() < gone:
        time.sleep(0.2)
    assert session_pids(proc.pid) == []


def test_evaluate_stopped_by_group_signal_writes_nothing_half(tmp_path):
    """A large suite stopped midway: a prompt exit, and no table file at all
    (each is written whole, after every map is done), no temp file left."""
    from curinav_ros.runtime.torch_policy import default_model_path

    out = tmp_path / "tables"
    proc = _start_cli(
        "evaluate", "--model", str(default_model_path()), "--maps", "map1", "map2", "map3", "map4",
        "--episodes", "300", "--out", str(out), cwd=tmp_path,
    )  # fmt: skip
    # the first progress line: imports done, the signal handlers in place, map1 being evaluated
    seen = _read_until(proc, "evaluate: map 1/4 map1: ", 180.0)
    assert proc.poll() is None, seen + proc.communicate()[0]
    code, output = _stop_group(proc)
    output = seen + output
    assert code == 128 + signal.SIGTERM, output
    assert "curinav evaluate: interrupted by SIGTERM" in output, output
    assert not out.exists() or list(out.iterdir()) == []
