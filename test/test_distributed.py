"""`curinav train --backend distributed` as real torchrun jobs on this machine:
two torchrun "nodes" (--nnodes 2, one c10d rendezvous on 127.0.0.1), resume
across backends, a worker killed and the job finishing after torchrun's
restart, SIGTERM, a dead server, and no socket off loopback. Small budgets on
a small open map; no timing assertions beyond generous bounds on "it ended"."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest
import torch
from conftest import box, write_map

from curinav_ros.learning.eval.evaluation import evaluate, generate_episodes
from curinav_ros.learning.train.distributed import read_workers_file
from curinav_ros.learning.train.shared import build_shared
from curinav_ros.learning.train.torchrun import LoopbackNetworkError, loopback_network
from curinav_ros.learning.train.trainer import PROGRESS_FIELDS, Trainer
from curinav_ros.model.checkpoint import build_models, load_checkpoint
from curinav_ros.model.config import TrainConfig

# torchrun without its DNS lookup of this host (curinav_ros/learning/torchrun.py)
TORCHRUN = [sys.executable, "-m", "curinav_ros.learning.train.torchrun"]
# The command prefix of this file's network namespace: every job runs in one
# whose only interface is loopback, since torch's c10d store asks the resolver
# for the name of ::ffff:127.0.0.1 (learning/torchrun.py); ss looks in there.
IN_LOOPBACK: list[str] = []
ENDED_WITHIN_S = 60.0
# Loopback only (SPEC: networking); the rendezvous ports of this file's jobs.
ENV = {"TP_SOCKET_IFNAME": "lo", "GLOO_SOCKET_IFNAME": "lo", "OMP_NUM_THREADS": "1"}


@pytest.fixture(scope="module", autouse=True)
def loopback_namespace():
    """The namespace's command prefix, or None where the system allows none (no
    root, no user namespaces): the jobs then run on the host's loopback and the
    socket check still applies, but the resolver may see c10d's lookups."""
    try:
        with loopback_network() as prefix:
            IN_LOOPBACK[:] = prefix
            yield prefix
            IN_LOOPBACK.clear()
    except LoopbackNetworkError as exc:
        warnings.warn(f"distributed tests on the host network: {exc}", stacklevel=1)
        yield None


@pytest.fixture(scope="module")
def box_map(tmp_path_factory) -> Path:
    return write_map(
        tmp_path_factory.mktemp("box"), box(2.4, 2.4, wall_m=0.04, resolution=0.02), 0.02, name="box"
    )


def write_config(
    path: Path,
    box_map: Path,
    steps: int,
    robots: int = 4,
    checkpoint_s: float = 3600.0,
    stop_at: float = 1.01,
    eval_episodes: int = 5,
) -> Path:
    # the learning settings of test_training.small_config
    path.write_text(
        "variant: distributed_test\n"
        "a3c: {lr: 1.0e-3, rollout_steps: 20}\n"
        "icm: {lr: 1.0e-3, intrinsic_clip: 0.02}\n"
        f"run: {{map: '{box_map}', robots_per_worker: {robots}, total_env_steps: {steps}, seed: 3,"
        f" eval_interval_env_steps: 5000, eval_episodes: {eval_episodes},"
        f" checkpoint_interval_s: {checkpoint_s},"
        f" stop_at_success: {stop_at}}}\n"
    )
    return path


class Node:
    """One torchrun agent (a "machine"), in a session of its own."""

    def __init__(
        self,
        out: Path,
        port: int,
        nnodes: int,
        nproc: int,
        node_rank: int,
        train_args: list[str],
        max_restarts: int = 0,
    ) -> None:
        # c10d orders the nodes by --local-addr: the first node holds rank 0, the server.
        cmd = [
            *IN_LOOPBACK, *TORCHRUN,
            "--nnodes", str(nnodes), "--nproc-per-node", str(nproc), "--node-rank", str(node_rank),
            "--rdzv-backend", "c10d", "--rdzv-endpoint", f"127.0.0.1:{port}", "--rdzv-id", f"test{port}",
            "--rdzv-conf", f"is_host={int(node_rank == 0)}", "--local-addr", f"127.0.0.{node_rank + 1}",
            "--max-restarts", str(max_restarts), "--monitor-interval", "0.5",
            "-m", "curinav_ros.cli.main", "train", "--backend", "distributed", "--out", str(out), "--quiet",
            *train_args,
        ]  # fmt: skip
        self.proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
            env={**os.environ, **ENV},
        )

    def ranks(self) -> dict[int, int]:
        """Global rank -> pid of this agent's live worker processes."""
        found = {}
        for pid in descendants(self.proc.pid):
            try:
                environ = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
            except OSError:
                continue
            env = dict(e.split(b"=", 1) for e in environ if b"=" in e)
            try:
                cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
            except OSError:
                continue
            if b"RANK" in env and b"curinav_ros.cli.main" in cmdline:  # not the evaluator, not mp's tracker
                found[int(env[b"RANK"])] = pid
        return found

    def finish(self, timeout: float = ENDED_WITHIN_S) -> tuple[int, str]:
        try:
            output, _ = self.proc.communicate(timeout=timeout)
            return self.proc.returncode, output
        finally:
            self.kill()

    def kill(self) -> None:
        for pid in [self.proc.pid, *descendants(self.proc.pid)]:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.proc.wait()


def descendants(root: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if stat[0] != "Z":
                children.setdefault(int(stat[1]), []).append(int(entry.name))
    out, todo = [], [root]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def rows(out: Path) -> list[dict[str, str]]:
    path = out / "progress.csv"
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def wait_for(what: str, condition, nodes: list[Node], timeout: float = 180.0) -> None:
    end = time.monotonic() + timeout
    while not condition():
        for node in nodes:
            assert node.proc.poll() is None, node.finish()[1]
        assert time.monotonic() < end, f"timed out waiting for {what}"
        time.sleep(0.2)


_SOCKET = re.compile(r"^(\S+)\s+(\S+)\s+\d+\s+\d+\s+(\S+)\s+(\S+)\s+users:\((.*)\)$")


def _loopback_or_wildcard(endpoint: str, listening: bool) -> bool:
    host = endpoint.rsplit(":", 1)[0].strip("[]").split("%")[0]
    if host.startswith("::ffff:"):
        host = host[len("::ffff:") :]
    if listening and host in ("*", "0.0.0.0", "::"):
        return True
    return host == "::1" or host.startswith("127.")


def sockets_of(pids: set[int], text: str | None = None) -> list[str]:
    """The lines of `ss -tuanpH` (``text``, by default run now in the jobs' network) that
    belong to one of ``pids``."""
    if text is None:
        ss = subprocess.run([*IN_LOOPBACK, "ss", "-tuanpH"], capture_output=True, text=True, check=True)
        text = ss.stdout
    mine = []
    for line in text.splitlines():
        m = _SOCKET.match(line.strip())
        if m is not None and {int(p) for p in re.findall(r"pid=(\d+)", m.group(5))} & pids:
            mine.append(line.strip())
    return mine


def off_loopback_sockets(pids: set[int], text: str | None = None, seen: list[str] | None = None) -> list[str]:
    """Sockets of ``pids`` that listen on, or connect to, a non-loopback address
    (``text``: the output of `ss -tuanpH`, by default run now); every socket of ``pids``
    is also appended to ``seen``."""
    mine = sockets_of(pids, text)
    if seen is not None:
        seen.extend(mine)
    bad = []
    for line in mine:
        m = _SOCKET.match(line)
        assert m is not None
        state, local, peer = m.group(2), m.group(3), m.group(4)
        listening = state in ("LISTEN", "UNCONN")
        if not _loopback_or_wildcard(local, listening) or not (
            listening or _loopback_or_wildcard(peer, listening=False)
        ):
            bad.append(line)
    return bad


@pytest.fixture(scope="module")
def two_node_run(box_map, tmp_path_factory):
    """One job: node 0 runs the server (rank 0) and 2 workers, node 1 two more. Node 1 is
    given a config of its own (other rollout length, robots, seed, no LSTM) and flags: its
    workers must take the run's config and network (spec and first weights) from the
    server instead (test_workers_json_accounts_for_every_worker checks their rollouts)."""
    tmp = tmp_path_factory.mktemp("dist")
    out = tmp / "run"
    # it stops once validation reaches 100 % (after 50,000-70,000 env steps), else at the budget
    cfg = write_config(tmp / "cfg.yaml", box_map, steps=200_000, stop_at=1.0, eval_episodes=10)
    other = tmp / "other.yaml"
    other.write_text(
        "variant: not_the_servers\na3c: {rollout_steps: 7}\nnetwork: {use_lstm: false}\n"
        "run: {map: map2, robots_per_worker: 3, total_env_steps: 500, seed: 99}\n"
    )
    nodes = [
        Node(out, 29611, 2, 3, 0, ["--config", str(cfg)]),
        Node(out, 29611, 2, 2, 1, ["--config", str(other), "--seed", "98", "--robots-per-worker", "1"]),
    ]
    sockets: list[str] = []
    seen: list[str] = []  # every socket of the job's processes that ss listed
    ranks: dict[int, int] = {}

    def sample() -> None:  # the live ranks and every process's sockets
        nonlocal ranks
        ranks = {**ranks, **nodes[0].ranks(), **nodes[1].ranks()}
        pids = {n.proc.pid for n in nodes} | {p for n in nodes for p in descendants(n.proc.pid)}
        sockets.extend(off_loopback_sockets(pids, seen=seen))

    try:
        # sampled from the start: a fast run may reach 100 % at its first evaluation and end
        wait_for("every rank and the first evaluation",
                 lambda: sample() or (len(ranks) == 5 and len(rows(out)) >= 1), nodes)
        for _ in range(2):  # and while training goes on
            if all(n.proc.poll() is None for n in nodes):
                sample()
                time.sleep(1.0)
        results = [node.finish(timeout=240.0) for node in nodes]
    finally:
        for node in nodes:
            node.kill()
    return out, results, (sockets, seen), ranks


def test_two_node_job_learns_on_loopback_only(two_node_run):
    out, results, (sockets, seen), ranks = two_node_run
    for code, output in results:
        assert code == 0, output
    assert sorted(ranks) == [0, 1, 2, 3, 4], ranks  # the server and 2 + 2 workers
    assert sockets == [], sockets
    # ... and that check looked where the job was: ss listed the rendezvous store's listening
    # socket and sockets of every rank (in the wrong namespace, or for the wrong processes, it
    # would have seen none, and found none off loopback either)
    assert any(" LISTEN " in f" {s} " and ":29611 " in s for s in seen), seen
    owners = {int(p) for s in seen for p in re.findall(r"pid=(\d+)", s)}
    assert set(ranks.values()) <= owners, (ranks, seen)
    data = load_checkpoint(out / "checkpoint.pt")
    cfg = data["train_config_obj"]
    assert cfg.run.workers == 4 and data["counters"]["env_steps"] > 0
    # reward rising as in test_training's local run, for the model the run stopped at
    episodes = generate_episodes(cfg.run.map, 40, seed=11, sim=cfg.sim)
    before = evaluate(build_shared(cfg).actor_critic, cfg.run.map, episodes, cfg.sim).summary()
    best = load_checkpoint(out / "best.pt")
    after = evaluate(build_models(best)[0], cfg.run.map, episodes, cfg.sim).summary()
    # Learning shows as more reward or, for a policy that stopped colliding but still times out
    # on some episodes (a long timeout costs more reward than an early collision), as more
    # successes; an untrained or broken learner shows neither.
    learned = after["success_pct"] >= before["success_pct"] + 20.0
    assert learned or after["reward_mean"] > before["reward_mean"] + 1.0, (before, after)
    progress = rows(out)
    assert progress and list(progress[0]) == PROGRESS_FIELDS
    assert all(math.isfinite(float(r["policy_entropy"])) for r in progress)  # counts reach rank 0
    assert best["counters"]["best_success"] == max(float(r["success_ratio"]) for r in progress) == 1.0


def test_workers_json_accounts_for_every_worker(two_node_run):
    out, _, _, ranks = two_node_run
    workers = json.loads((out / "workers.json").read_text())["workers"]
    assert sorted(int(r) for r in workers) == [1, 2, 3, 4]
    counters = load_checkpoint(out / "checkpoint.pt")["counters"]
    assert sum(w["env_steps"] for w in workers.values()) == counters["env_steps"]
    assert sum(w["rollouts"] for w in workers.values()) == counters["updates"]
    for rank, w in workers.items():
        assert w["pid"] == ranks[int(rank)] and w["host"] and w["restarts"] == 0
        assert w["rollouts"] > 0
        # the server's rollout length x robots (20 x 4), also on node 1, whose own config
        # and flags said 7 x 3 and 1 robot (and no LSTM: the job ran on the server's network)
        assert w["env_steps"] == 80 * w["rollouts"], (rank, w)


def test_resume_across_backends_and_a_killed_worker_restarts_the_job(two_node_run, tmp_path):
    """The two-node run continues on the local backend; that run continues on the
    distributed one (--resume), where a worker is killed: torchrun restarts the
    group (SIGTERM to the server, which saves), rank 0 resumes by itself, and the
    job reaches its budget. Weights, Adam statistics and counters carry through."""
    src, _, _, _ = two_node_run
    out = tmp_path / "run"
    out.mkdir()
    for name in ("progress.csv", "config.yaml", "workers.json"):
        (out / name).write_bytes((src / name).read_bytes())
    # the same run, but training on past 100 % validation (the fixture's stopped there)
    raw = torch.load(src / "checkpoint.pt", weights_only=True)
    raw["train_config"]["run"]["stop_at_success"] = 1.01
    torch.save(raw, out / "checkpoint.pt")
    before = load_checkpoint(out / "checkpoint.pt")
    assert before["train_config_obj"].run.workers == 4
    # one local worker (this machine's size; the run's 4 would also do)
    local = Trainer.resume(out, total_env_steps=before["counters"]["env_steps"] + 1_000, workers=1)
    assert local.config.variant == "distributed_test"
    assert local.shared.total("updates") == before["counters"]["updates"]
    assert local.run(progress=False) == 0
    middle = load_checkpoint(out / "checkpoint.pt")
    assert middle["counters"]["starts"] == before["counters"]["starts"] + 1
    adam_steps = [float(c["optim_actor_critic"]["state"][0]["step"]) for c in (before, middle)]
    assert adam_steps[1] > adam_steps[0]

    budget = int(middle["counters"]["env_steps"]) + 15_000
    node = Node(out, 29613, 1, 3, 0, ["--resume", "--steps", str(budget)], max_restarts=1)
    try:

        def registered() -> bool:  # rank 2 said hello to the server
            pid = node.ranks().get(2)
            worker = read_workers_file(out).get("workers", {}).get("2", {})
            return pid is not None and worker.get("pid") == pid

        wait_for("worker rank 2 to start", registered, [node])
        time.sleep(2.0)  # training
        victim = node.ranks()[2]
        os.kill(victim, signal.SIGKILL)
        code, output = node.finish(timeout=240.0)
    finally:
        node.kill()
    assert code == 0, output
    log = (out / "run.log").read_text()
    assert "interrupted by SIGTERM" in log.split("torchrun restarted the job")[0], log  # saved first
    after = load_checkpoint(out / "checkpoint.pt")
    assert after["counters"]["starts"] == middle["counters"]["starts"] + 2
    assert after["counters"]["env_steps"] >= budget
    assert after["train_config_obj"].run.workers == 2  # torchrun's worker ranks now
    assert float(after["optim_actor_critic"]["state"][0]["step"]) > adam_steps[1]
    workers = json.loads((out / "workers.json").read_text())["workers"]
    # ranks 1, 2: this job's two starts after the two-node start; 3, 4: the two-node start only
    assert {r: w["restarts"] for r, w in workers.items()} == {"1": 2, "2": 2, "3": 0, "4": 0}
    assert workers["2"]["pid"] != victim


def test_a_dead_server_ends_the_other_machines_workers(box_map, tmp_path):
    """The server is SIGKILLed: the workers on the other machine, whom nobody
    signals, end within seconds and say why."""
    out = tmp_path / "run"
    args = ["--config", str(write_config(tmp_path / "cfg.yaml", box_map, steps=10**9, robots=2))]
    nodes = [Node(out, 29615, 2, 1, 0, args), Node(out, 29615, 2, 2, 1, args)]
    try:
        wait_for("the first evaluation", lambda: len(rows(out)) >= 1, nodes)
        workers = nodes[1].ranks()
        assert sorted(workers) == [1, 2]
        os.kill(nodes[0].ranks()[0], signal.SIGKILL)
        t0 = time.monotonic()
        while any(pid in descendants(nodes[1].proc.pid) for pid in workers.values()):
            assert time.monotonic() - t0 < 20.0, "the workers outlived the server"
            time.sleep(0.1)
        code, output = nodes[1].finish()
    finally:
        for n in nodes:
            n.kill()
    assert code != 0
    assert output.count("lost the parameter server") == 2, output


def test_sigterm_to_the_torchrun_agent_saves_and_ends_the_job(box_map, tmp_path):
    """`kill PID` of torchrun (the agent, not its workers): it forwards SIGTERM to its
    processes, the server saves a checkpoint that resumes, and nothing is left running."""
    out = tmp_path / "run"
    args = ["--config", str(write_config(tmp_path / "cfg.yaml", box_map, steps=10**9, robots=2))]
    node = Node(out, 29617, 1, 2, 0, args)
    try:
        wait_for("the first evaluation", lambda: len(rows(out)) >= 1, [node])
        job = [node.proc.pid, *descendants(node.proc.pid)]
        assert b"curinav_ros.learning.train.torchrun" in Path(f"/proc/{node.proc.pid}/cmdline").read_bytes()
        os.kill(node.proc.pid, signal.SIGTERM)
        code, output = node.finish()
    finally:
        node.kill()
    assert code != 0, output  # torchrun reports its group as failed (stopped by a signal)
    assert "interrupted by SIGTERM" in (out / "run.log").read_text()
    data = load_checkpoint(out / "checkpoint.pt")
    assert data["counters"]["env_steps"] > 0 and data["counters"]["starts"] == 1
    assert data["optim_actor_critic"]["state"]
    end = time.monotonic() + 10.0
    while (alive := [p for p in job if Path(f"/proc/{p}").exists() and _live(p)]) and time.monotonic() < end:
        time.sleep(0.2)
    assert alive == [], alive


def _live(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_the_jobs_network_has_only_loopback_and_no_resolver(loopback_namespace):
    """In the namespace the reverse lookup that c10d makes of every connection
    fails at once instead of asking the resolver."""
    if loopback_namespace is None:
        pytest.skip("this system allows no network namespace (needs root or user namespaces)")
    links = subprocess.run([*loopback_namespace, "ip", "-o", "link"], capture_output=True, text=True)
    assert [line.split(":")[1].strip() for line in links.stdout.splitlines()] == ["lo"], links.stdout
    lookup = "import socket; socket.getnameinfo(('::ffff:127.0.0.1', 80, 0, 0), 0)"
    t0 = time.monotonic()
    proc = subprocess.run([*loopback_namespace, sys.executable, "-c", lookup], capture_output=True, text=True)
    assert proc.returncode == 1 and "name resolution" in proc.stderr, proc.stderr
    assert time.monotonic() - t0 < 20.0  # no resolver timeout (5 s per try) on the way


def test_the_loopback_check_flags_what_leaves_the_machine():
    ss = [
        'tcp LISTEN 0 4096 *:29611 *:* users:(("torchrun",pid=10,fd=3))',
        'tcp LISTEN 0 4096 [::]:29612 [::]:* users:(("python",pid=11,fd=3))',
        'tcp ESTAB 0 0 127.0.0.1:40000 127.0.0.1:29611 users:(("python",pid=11,fd=4))',
        'tcp ESTAB 0 0 [::ffff:127.0.0.1]:29611 [::ffff:127.0.0.1]:40000 users:(("torchrun",pid=10,fd=5))',
        'tcp LISTEN 0 128 10.1.2.3:5000 0.0.0.0:* users:(("python",pid=11,fd=6))',
        'tcp ESTAB 0 0 10.1.2.3:40001 169.254.169.254:80 users:(("python",pid=10,fd=7))',
        'tcp ESTAB 0 0 10.1.2.3:40002 8.8.8.8:443 users:(("other",pid=99,fd=7))',
    ]
    bad = off_loopback_sockets({10, 11}, "\n".join(ss))
    assert bad == ss[4:6]


def test_outside_torchrun_the_backend_says_how_to_start_it(tmp_path, capsys, monkeypatch):
    from curinav_ros.cli.main import main
    from curinav_ros.learning.train.distributed import DistributedConfig, TorchrunEnv, rpc_options

    for var in ("RANK", "WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT"):
        monkeypatch.delenv(var, raising=False)
    assert main(["train", "--backend", "distributed", "--steps", "10", "--out", str(tmp_path)]) == 2
    assert (
        "runs under torchrun (RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT not set)" in capsys.readouterr().err
    )
    assert main(["train", "--backend", "distributed", "--workers", "2", "--out", str(tmp_path)]) == 2
    assert "drop --workers" in capsys.readouterr().err
    env = TorchrunEnv.from_environ(
        {"RANK": "1", "WORLD_SIZE": "3", "MASTER_ADDR": "10.0.0.1", "MASTER_PORT": "1"}
    )
    monkeypatch.setenv("TP_SOCKET_IFNAME", "lo")
    with pytest.raises(RuntimeError, match="MASTER_ADDR is 10.0.0.1, another machine"):
        rpc_options(env, DistributedConfig(), threads=2)


def test_bench_server_capacity_with_synthetic_workers():
    """`curinav bench train --backend distributed`, its server-capacity part: a
    real job (the rollout part runs the same job with real workers), tiny
    durations, no timing assertions."""
    from curinav_ros.bench.distributed_bench import bench_server_capacity
    from curinav_ros.resources import config_dir

    config = config_dir() / "train" / "icm_entropy_fast.yaml"
    capacity = bench_server_capacity(config, workers=2, seconds=0.5, warmup_s=0.0)
    assert capacity.workers == 2 and capacity.env_steps == 0
    assert capacity.updates > 0 and capacity.updates_per_s > 0


class _FakeFuture:
    def __init__(self, log: list, name: str, fn, args) -> None:
        self.log, self.name, self.fn, self.args = log, name, fn, args

    def wait(self):
        self.log.append(("answered", self.name))
        return self.fn(*self.args)


def _remote_store(monkeypatch, overlap: bool):
    """A RemoteStore whose RPC is a fake server in this process: the hello
    answers zeros, the k-th push answers weights all equal to k."""
    from curinav_ros.learning.train import distributed as dist
    from curinav_ros.model.networks import ActorCritic, NetworkSpec
    from curinav_ros.processes import StopRequest

    log: list = []
    model = ActorCritic(NetworkSpec())
    pushes = []

    def hello(rank, host, pid):
        zeros = [torch.zeros_like(p) for p in model.parameters()]
        return {"config": TrainConfig(), "seed": 1, "actor_critic_spec": model.spec, "icm_spec": None,
                "actor_critic": zeros, "icm": None}

    def push(rank, grads, counts, final):
        pushes.append(final)
        k = float(len(pushes))
        return (None if final else ([torch.full_like(p, k) for p in model.parameters()], None)), dist.RUNNING

    fakes = {"_hello": hello, "_push": push}

    def rpc_async(to, fn, args, timeout):
        log.append(("sent", fn.__name__))
        return _FakeFuture(log, fn.__name__, fakes[fn.__name__], args)

    monkeypatch.setattr(dist.rpc, "rpc_async", rpc_async)
    settings = dist.DistributedConfig(overlap_exchange=overlap)
    return dist.RemoteStore(1, settings, StopRequest()), ActorCritic(NetworkSpec()), log, pushes


@pytest.mark.parametrize("overlap", [True, False])
def test_the_worker_overlaps_its_exchange_with_the_next_rollout(monkeypatch, overlap):
    store, local, log, pushes = _remote_store(monkeypatch, overlap)
    grads = [torch.ones_like(p) for p in local.parameters()]
    weight = lambda: float(next(local.parameters()).detach().flatten()[0])  # noqa: E731
    log.clear()
    store.apply_gradients("actor_critic", grads)
    store.pull(local, None)  # update 1 sent
    if overlap:
        # not waited for: the next rollout runs on the weights held before it (the hello's)
        assert log == [("sent", "_push")] and weight() == 0.0
    else:
        assert log == [("sent", "_push"), ("answered", "_push")] and weight() == 1.0
    store.apply_gradients("actor_critic", grads)
    store.pull(local, None)  # update 2 sent; with overlap, update 1's answer is loaded first
    assert weight() == (1.0 if overlap else 2.0)
    store.close()  # any exchange in flight is answered before the final one
    assert pushes == [False, False, True]
    assert log[-2:] == [("sent", "_push"), ("answered", "_push")] and store.in_flight is None


def test_the_launcher_names_this_machine_by_local_addr_without_dns(monkeypatch):
    """torchrun's agent writes socket.getfqdn() into its status events (a DNS
    query where /etc/hosts has no reverse entry); under curinav_ros.learning.train.torchrun
    it gets --local-addr, and other names still go to the real lookup."""
    import socket

    import torch.distributed.run
    from torch.distributed.elastic.agent.server import api

    from curinav_ros.learning.train import torchrun

    asked: list[str] = []
    monkeypatch.setattr(socket, "getfqdn", lambda name="": asked.append(name) or "resolved.example")
    seen = {}

    def fake_torchrun_main(args):
        seen["args"] = args
        seen["agent_host"] = api._get_fq_hostname()  # what the status events record
        seen["default"] = socket.getfqdn()
        seen["other"] = socket.getfqdn("other.example")

    monkeypatch.setattr(torch.distributed.run, "main", fake_torchrun_main)
    args = ["--nnodes", "1", "--local-addr", "127.0.0.7", "-m", "curinav_ros.cli.main", "train"]
    args += ["--local-addr", "x"]  # the script's own argument, not torchrun's
    torchrun.main(args)
    assert seen["args"] == args and seen["agent_host"] == seen["default"] == "127.0.0.7"
    assert seen["other"] == "resolved.example"
    assert asked == ["other.example"]
    assert torchrun.local_addr_from_args(["--nnodes", "2", "--local_addr=10.0.0.3", "s.py"]) == "10.0.0.3"
    assert torchrun.local_addr_from_args(["--nnodes", "1", "s.py"]) is None
    # without --local-addr: the kernel's host name, still no lookup
    monkeypatch.setattr(socket, "getfqdn", lambda name="": asked.append(name) or "resolved.example")
    torchrun.main(["--nnodes", "1", "s.py"])
    assert seen["agent_host"] == socket.gethostname() and asked == ["other.example", "other.example"]
