"""Training across machines: the A3C + ICM trainer on torch.distributed.

`curinav train --backend distributed` runs in every process that torchrun
starts, on every machine (README: Training on several machines):

- Rank 0 is the parameter server and the coordinator: a ``Trainer`` (the local
  backend's, with its shared-memory models, Adam statistics, evaluator
  process, progress.csv, checkpoints and best.pt) whose workers are the other
  ranks instead of local processes. Each gradient a worker sends is applied as
  it arrives (A3C: no barrier between workers; one lock orders the
  applications inside the server) and answered with the fresh weights.
- Every other rank is a rollout worker: ``worker.Worker`` (the same rollout and
  loss code as the local backend) trained against a ``RemoteStore``, its
  ParameterStore over RPC: the gradients of an update wait in the store and go
  to the server, with the worker's count deltas, when the worker next pulls
  its weights. Its config, seed and first weights come from the server, so the
  other machines need neither the run directory nor the config file.

Checkpoints are the local backend's, so a run resumes on either backend. A
restart of the same torchrun job (``--max-restarts``, after a process died)
resumes from the run's checkpoint without ``--resume``: rank 0 recognises its
own job by the torchrun agent that started it (workers.json, "job").

Transport: torch.distributed.rpc over TensorPipe (``uv`` sockets only, the
basic channel: no shared-memory or InfiniBand surprises), rendezvous through
torchrun's store (MASTER_ADDR / MASTER_PORT, ``init_method="env://"``).
"""

from __future__ import annotations

import ipaddress
import json
import os
import socket
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from datetime import timedelta
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
import torch.distributed.rpc as rpc

from curinav_ros.core.files import atomic_write_bytes
from curinav_ros.learning.train.shared import COUNTS, SharedTraining
from curinav_ros.learning.train.trainer import CHECKPOINT, Trainer, TrainingError, worker_seed
from curinav_ros.learning.train.worker import Worker
from curinav_ros.model.config import TrainConfig
from curinav_ros.model.networks import ICM, ActorCritic
from curinav_ros.processes import StopRequest, exit_status, say

SERVER = "server"  # rank 0's name in the RPC group
WORKERS_FILE = "workers.json"
# What a push answers besides the weights.
RUNNING, DONE, ABORTED = 0, 1, 2
_C = {name: i for i, name in enumerate(COUNTS)}


@dataclass(frozen=True)
class DistributedConfig:
    """How the processes talk. Only overlap_exchange touches what is learned:
    with it a rollout's weights are one update older (A3C's usual staleness)."""

    # A worker whose call to the server is unanswered this long stops (the
    # server hung, or its machine is gone without closing the connection).
    rpc_timeout_s: float = 60.0
    # At the end the server waits at most this long for every worker's last
    # update and counts before the final checkpoint.
    goodbye_wait_s: float = 10.0
    # The default of TP_SOCKET_IFNAME / GLOO_SOCKET_IFNAME: the network
    # interface the processes bind to and advertise (set the variables to the
    # interface that reaches the other machines).
    socket_ifname: str = "lo"
    # RPC handler threads of the server (the applications themselves are
    # serialised by one lock; more threads let transfers overlap them).
    server_threads: int = 8
    # A worker sends each update without waiting and collects its next rollout
    # with the weights of its previous exchange (one update older), so the
    # round trip overlaps the simulation; False: wait for the fresh weights
    # before every rollout.
    overlap_exchange: bool = True


class DistributedError(RuntimeError):
    """The distributed backend cannot start or continue; the message says why."""


class ServerGone(DistributedError):
    """A worker lost the parameter server."""


@dataclass(frozen=True)
class TorchrunEnv:
    """What torchrun tells each process it starts (its environment variables)."""

    rank: int
    world_size: int
    master_addr: str
    master_port: int
    restart_count: int

    @classmethod
    def from_environ(cls, env: dict[str, str] | None = None) -> TorchrunEnv:
        env = dict(os.environ if env is None else env)
        missing = [k for k in ("RANK", "WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT") if k not in env]
        if missing:
            raise DistributedError(
                f"--backend distributed runs under torchrun ({', '.join(missing)} not set), e.g. "
                "torchrun --nnodes 1 --nproc-per-node 3 --rdzv-backend c10d --rdzv-endpoint 127.0.0.1:29600 "
                "--local-addr 127.0.0.1 -m curinav_ros.cli.main train --backend distributed ... "
                "(README: Training on several machines)"
            )
        try:
            got = cls(
                rank=int(env["RANK"]),
                world_size=int(env["WORLD_SIZE"]),
                master_addr=env["MASTER_ADDR"],
                master_port=int(env["MASTER_PORT"]),
                restart_count=int(env.get("TORCHELASTIC_RESTART_COUNT", "0")),
            )
        except ValueError as exc:
            raise DistributedError(f"torchrun environment: {exc}") from None
        if got.world_size < 2:
            raise DistributedError(
                f"--backend distributed needs at least 2 processes (rank 0 the server, the others "
                f"workers); WORLD_SIZE is {got.world_size}"
            )
        return got


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host == "localhost"


def rpc_options(
    env: TorchrunEnv, settings: DistributedConfig, threads: int, init_method: str = "env://"
) -> rpc.TensorPipeRpcBackendOptions:
    """TensorPipe over plain sockets on the configured interface."""
    os.environ.setdefault("TP_SOCKET_IFNAME", settings.socket_ifname)
    os.environ.setdefault("GLOO_SOCKET_IFNAME", settings.socket_ifname)
    if not _is_loopback(env.master_addr) and os.environ["TP_SOCKET_IFNAME"] == "lo":
        raise DistributedError(
            f"MASTER_ADDR is {env.master_addr}, another machine, but TP_SOCKET_IFNAME is 'lo' "
            "(loopback cannot reach it): set TP_SOCKET_IFNAME and GLOO_SOCKET_IFNAME to the network "
            "interface that does (e.g. eth0) on every machine"
        )
    return rpc.TensorPipeRpcBackendOptions(
        num_worker_threads=threads,
        rpc_timeout=settings.rpc_timeout_s,
        init_method=init_method,
        _transports=["uv"],
        _channels=["basic"],
    )


# -- rank 0: the parameter server ---------------------------------------------------

_SERVER: ParameterServer | None = None  # rank 0's server, for the RPC handlers below


def _hello(rank: int, host: str, pid: int) -> dict[str, Any]:
    return _server().hello(rank, host, pid)


def _push(rank: int, grads: dict[str, list], counts: torch.Tensor, final: bool) -> tuple:
    return _server().push(rank, grads, counts, final)


def _server() -> ParameterServer:
    if _SERVER is None:
        raise DistributedError("this process is not the parameter server (rank 0)")
    return _SERVER


def serve(server: ParameterServer | None) -> None:
    """Make ``server`` the one this process's RPC handlers use (None: none)."""
    global _SERVER
    _SERVER = server


def _parameters(model: torch.nn.Module | None) -> list[torch.Tensor] | None:
    return None if model is None else [p.detach().clone() for p in model.parameters()]


class ParameterServer:
    """The shared models and Adam statistics of the local backend (a
    ``SharedTraining``), fed by remote workers: each push is applied as it
    arrives and answered with the fresh weights. Worker rank r >= 1 adds to
    counts row r - 1. ``workers`` holds, per rank, what workers.json shows."""

    def __init__(
        self,
        shared: SharedTraining,
        config: TrainConfig,
        start_index: int,
        workers: dict[int, dict[str, Any]] | None = None,
        on_hello: Callable[[], None] | None = None,
    ) -> None:
        self.shared = shared
        self.config = config
        self.start_index = start_index
        self.lock = threading.Lock()  # orders applications, count updates and saves
        self.workers: dict[int, dict[str, Any]] = dict(workers or {})
        self.on_hello = on_hello  # called (under the lock) after a worker registered
        self.started: set[int] = set()  # ranks that said hello in this start
        self.finished: set[int] = set()  # ranks that sent their last update
        self.applied = 0  # gradient pushes applied (`curinav bench train`: server capacity)
        self.clean_end = False  # set before the stop: the workers end with status 0
        self.closed = False  # after the stop: no more applications (the final save follows)

    def hello(self, rank: int, host: str, pid: int) -> dict[str, Any]:
        sh = self.shared
        with self.lock:
            info = self.workers.get(rank)
            self.workers[rank] = {
                "host": host,
                "pid": pid,
                "rollouts": int(info["rollouts"]) if info else 0,
                "env_steps": int(info["env_steps"]) if info else 0,
                "restarts": int(info.get("restarts", 0)) + 1 if info else 0,
            }
            self.started.add(rank)
            if self.on_hello is not None:
                self.on_hello()
            return {
                "config": self.config,
                "seed": worker_seed(self.config, self.start_index, rank - 1),
                "actor_critic_spec": sh.actor_critic.spec,
                "icm_spec": sh.icm.spec if sh.icm is not None else None,
                "actor_critic": _parameters(sh.actor_critic),
                "icm": _parameters(sh.icm),
            }

    def push(self, rank: int, grads: dict[str, list], counts: torch.Tensor, final: bool) -> tuple:
        """Apply one worker's update; answer (weights or None, stop code)."""
        sh = self.shared
        with self.lock:
            if not self.closed:
                if grads:
                    sh.set_learning_rates(self.config)
                    for part, part_grads in grads.items():
                        sh.apply_gradients(part, part_grads)
                    self.applied += 1
                sh.counts[rank - 1] += counts
                info = self.workers[rank]
                info["rollouts"] += int(counts[_C["updates"]])
                info["env_steps"] += int(counts[_C["env_steps"]])
            if final:
                self.finished.add(rank)
            code = RUNNING
            if sh.stop_requested():
                code = DONE if self.clean_end else ABORTED
            if final or code != RUNNING:
                return None, code
            return (_parameters(sh.actor_critic), _parameters(sh.icm)), code

    def wait_for_last_updates(self, seconds: float) -> list[int]:
        """After the stop: wait (at most ``seconds``) for every worker of this
        start to send its last update, then close; returns the ranks that did not."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            with self.lock:
                if self.started <= self.finished:
                    break
            time.sleep(0.05)
        with self.lock:
            self.closed = True
            return sorted(self.started - self.finished)


def job_identity() -> dict[str, Any]:
    """The torchrun agent that started this process: the same after a
    --max-restarts restart of the job, different in any other start."""
    agent = os.getppid()
    try:
        started = int(Path(f"/proc/{agent}/stat").read_text().rsplit(")", 1)[1].split()[19])
    except (OSError, IndexError, ValueError):
        started = -1
    return {"host": socket.gethostname(), "agent_pid": agent, "agent_started": started}


def read_workers_file(out: Path) -> dict[str, Any]:
    """A run's workers.json, or {} if it has none or it is unreadable."""
    try:
        data = json.loads((out / WORKERS_FILE).read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


class RemoteWorkers:
    """The coordinator's worker pool when the workers are the other torchrun
    ranks: a parameter server that they pull weights from and push gradients
    to, and workers.json (who took part, over the whole run)."""

    files = (WORKERS_FILE,)

    def __init__(
        self, env: TorchrunEnv, settings: DistributedConfig, job: dict[str, Any] | None = None
    ) -> None:
        self.env = env
        self.settings = settings
        self.job = job or job_identity()
        self.server: ParameterServer | None = None

    def bind(self, trainer: Trainer) -> None:
        self.trainer = trainer
        # Per worker rank, over the whole run (earlier starts from workers.json).
        previous = read_workers_file(trainer.out).get("workers", {}) if trainer.resumed else {}
        self.server = ParameterServer(
            trainer.shared,
            trainer.worker_config,
            start_index=int(trainer.counters["starts"]),
            workers={int(r): dict(v) for r, v in previous.items()},
            on_hello=self._write_workers,
        )

    def processes(self, ctx, start_index: int) -> list:
        return []  # the workers are the other torchrun ranks

    def finished(self, status: int) -> None:
        self.server.clean_end = status == 0

    def stopped(self) -> None:
        missing = self.server.wait_for_last_updates(self.settings.goodbye_wait_s)
        if missing:
            self.trainer.log.event(
                f"no last update from worker ranks {missing} within {self.settings.goodbye_wait_s:g} s"
            )

    def saving(self) -> threading.Lock:
        return self.server.lock  # a consistent model + optimizer state: no application half done

    def saved(self, name: str) -> None:
        if name == CHECKPOINT:
            self._write_workers()

    def _write_workers(self) -> None:
        data = {
            "job": self.job,
            "world_size": self.env.world_size,
            "workers": {str(rank): info for rank, info in sorted(self.server.workers.items())},
        }
        atomic_write_bytes(
            self.trainer.out / WORKERS_FILE, lambda f: f.write(json.dumps(data, indent=1).encode())
        )


def coordinator(
    config: TrainConfig,
    out: Path,
    env: TorchrunEnv,
    settings: DistributedConfig,
    resume: bool = False,
    total_env_steps: int | None = None,
    job: dict[str, Any] | None = None,
    overwrite: bool = False,
) -> Trainer:
    """Rank 0's Trainer: the local backend's coordinator with RemoteWorkers, as
    many as torchrun has other ranks now."""
    pool = RemoteWorkers(env, settings, job)
    workers = env.world_size - 1
    if resume:
        return Trainer.resume(out, total_env_steps=total_env_steps, workers=workers, pool=pool)
    return Trainer(
        config, out, total_env_steps=total_env_steps, workers=workers, overwrite=overwrite, pool=pool
    )


def _run_server(
    config: TrainConfig,
    out: Path,
    env: TorchrunEnv,
    settings: DistributedConfig,
    resume: bool,
    total_env_steps: int | None,
    progress: bool,
    overwrite: bool = False,
) -> int:
    job = job_identity()
    # A restart of this same torchrun job (--max-restarts) continues the run.
    restarted = read_workers_file(out).get("job") == job and (out / CHECKPOINT).is_file()
    trainer = coordinator(
        config, out, env, settings, resume=resume or restarted, total_env_steps=total_env_steps, job=job,
        overwrite=overwrite,
    )  # fmt: skip
    if restarted:
        trainer.log.event(f"torchrun restarted the job (restart count {env.restart_count}): resuming")
    serve(trainer.pool.server)
    init_rpc(SERVER, env, settings)
    try:
        return trainer.run(progress=progress)
    finally:
        rpc.shutdown(graceful=False)
        serve(None)


def init_rpc(name: str, env: TorchrunEnv, settings: DistributedConfig) -> None:
    """Join the RPC group (blocks until every rank has)."""
    threads = settings.server_threads if env.rank == 0 else 2
    options = rpc_options(env, settings, threads, init_method=_rpc_init_method(env, settings))
    with warnings.catch_warnings():
        # torch's own RPC start-up uses a deprecated process-group call and says so on every rank
        warnings.filterwarnings("ignore", message="You are using a Backend", category=UserWarning)
        rpc.init_rpc(name, rank=env.rank, world_size=env.world_size, rpc_backend_options=options)


_RPC_STORE_KEY = "curinav/rpc_store"  # "generation:port" of this start's RPC rendezvous store
_RPC_STORE: dist.TCPStore | None = None  # rank 0: that store's server, alive as long as the process


def _rpc_init_method(env: TorchrunEnv, settings: DistributedConfig) -> str:
    """Where the RPC group meets. torchrun's own store (MASTER_ADDR:MASTER_PORT,
    shared with its agents) outlives a restart of the group together with the
    keys the previous start's RPC agents left in it, which would send a new
    worker to a dead process. So each start meets in a fresh store that rank 0
    hosts on a free port, announced in torchrun's store; a worker takes the
    announced port once it accepts connections (a stale one from the previous
    start does not)."""
    if os.environ.get("TORCHELASTIC_USE_AGENT_STORE") != "True":
        return "env://"  # rank 0 hosts a fresh store at MASTER_PORT itself
    agent = dist.TCPStore(
        env.master_addr, env.master_port, is_master=False, timeout=timedelta(seconds=settings.rpc_timeout_s)
    )
    if env.rank == 0:
        # Hosted here (under torchrun every rank's RPC store is a client, rank 0's too).
        global _RPC_STORE
        _RPC_STORE = dist.TCPStore(
            env.master_addr, 0, is_master=True, wait_for_workers=False,
            timeout=timedelta(seconds=settings.rpc_timeout_s),
        )  # fmt: skip
        port = _RPC_STORE.port
        generation = agent.add(_RPC_STORE_KEY + "/generation", 1)
        agent.set(_RPC_STORE_KEY, f"{generation}:{port}")
        return f"tcp://{env.master_addr}:{port}"
    deadline = time.monotonic() + settings.rpc_timeout_s
    while True:
        port = int(agent.get(_RPC_STORE_KEY).decode().split(":")[1])
        try:
            socket.create_connection((env.master_addr, port), timeout=2.0).close()
            return f"tcp://{env.master_addr}:{port}"
        except OSError:
            if time.monotonic() > deadline:
                raise DistributedError(
                    f"the parameter server's RPC store at {env.master_addr}:{port} does not answer "
                    f"after {settings.rpc_timeout_s:g} s"
                ) from None
            time.sleep(0.2)


# -- ranks >= 1: the rollout workers ---------------------------------------------------


class RemoteStore:
    """A Worker's ParameterStore over RPC: gradients wait here until the next
    pull, which sends them (with the count deltas) and brings the weights the
    server answers with. ``actor_critic`` / ``icm`` hold those weights."""

    def __init__(self, rank: int, settings: DistributedConfig, stop: StopRequest) -> None:
        self.rank = rank
        self.timeout = settings.rpc_timeout_s
        self.overlap = settings.overlap_exchange
        self.stop = stop
        self.in_flight: Any = None  # the future of an exchange sent without waiting
        reply = self._call(_hello, rank, socket.gethostname(), os.getpid())
        self.config: TrainConfig = reply["config"]
        self.seed: int = reply["seed"]
        self.actor_critic = ActorCritic(reply["actor_critic_spec"])
        self.icm = ICM(reply["icm_spec"]) if reply["icm_spec"] is not None else None
        self._load(reply["actor_critic"], reply["icm"])
        # One row, as SharedTraining's, plus the carried row (unused here).
        self.counts = torch.zeros(2, len(COUNTS), dtype=torch.float64)
        self._sent = torch.zeros(len(COUNTS), dtype=torch.float64)
        self.pending: dict[str, list] = {}
        self.stop_code = RUNNING

    def _call(self, fn, *args) -> Any:
        return self._wait(self._send(fn, *args))

    def _send(self, fn, *args) -> Any:
        try:
            return rpc.rpc_async(SERVER, fn, args=args, timeout=self.timeout)
        except RuntimeError as exc:
            raise self._gone(exc) from None

    def _wait(self, future: Any) -> Any:
        try:
            return future.wait()
        except RuntimeError as exc:
            raise self._gone(exc) from None

    @staticmethod
    def _gone(exc: RuntimeError) -> ServerGone:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        where = os.environ.get("MASTER_ADDR", "?")
        return ServerGone(f"lost the parameter server (rank 0, {where}): {first}")

    def _load(self, actor_critic: list[torch.Tensor], icm: list[torch.Tensor] | None) -> None:
        with torch.no_grad():
            for p, w in zip(self.actor_critic.parameters(), actor_critic, strict=True):
                p.copy_(w)
            if self.icm is not None and icm is not None:
                for p, w in zip(self.icm.parameters(), icm, strict=True):
                    p.copy_(w)

    # -- ParameterStore --
    def should_stop(self) -> bool:
        return self.stop_code != RUNNING or self.stop.signum is not None

    def set_learning_rates(self, config: TrainConfig) -> None:
        """Nothing here: the server sets them, it holds the optimizers and the global step count."""

    def apply_gradients(self, part: str, grads: list[torch.Tensor | None]) -> None:
        self.pending[part] = [None if g is None else g.detach() for g in grads]

    def pull(self, actor_critic: ActorCritic, icm: ICM | None) -> None:
        self._receive()  # the previous exchange's weights, if one is in flight
        if self.pending:
            self._exchange(final=False, wait=not self.overlap)
        actor_critic.load_state_dict(self.actor_critic.state_dict())
        if icm is not None and self.icm is not None:
            icm.load_state_dict(self.icm.state_dict())

    def _exchange(self, final: bool, wait: bool = True) -> None:
        row = self.counts[0]
        delta = row - self._sent
        self._sent = row.clone()
        self.in_flight = self._send(_push, self.rank, self.pending, delta, final)
        self.pending = {}
        if wait:
            self._receive()

    def _receive(self) -> None:
        if self.in_flight is None:
            return
        future, self.in_flight = self.in_flight, None
        weights, self.stop_code = self._wait(future)
        if weights is not None:
            self._load(*weights)

    def close(self) -> None:
        """The last update and counts (the server waits for them before its final save)."""
        self._receive()
        self._exchange(final=True)


def _run_worker(env: TorchrunEnv, settings: DistributedConfig) -> int:
    init_rpc(f"worker{env.rank}", env, settings)
    who = f"curinav train: worker rank {env.rank} ({socket.gethostname()}, pid {os.getpid()})"
    status = 0
    try:
        # The stop signals (torchrun forwards SIGTERM when it stops or restarts
        # the group) end the loop after the current update, which still reaches the server.
        with StopRequest().installed() as stop:
            store = RemoteStore(env.rank, settings, stop)
            torch.manual_seed(store.seed)
            np.random.seed(store.seed % (2**32))
            Worker(0, store.config, store, store.seed).run()
            store.close()
        if stop.signum is not None:
            status = exit_status(stop.signum)
        elif store.stop_code == ABORTED:
            # Not a clean end (the server was stopped or restarted by torchrun):
            # exit as failed, so torchrun restarts this machine's group too.
            say(f"{who}: the parameter server stopped the run before its end; exiting", error=True)
            status = 1
    except ServerGone as exc:
        say(f"{who}: {exc}; exiting (torchrun restarts the job if --max-restarts allows)", error=True)
        status = 1
    finally:
        rpc.shutdown(graceful=False)
    return status


def train_distributed(
    config: TrainConfig,
    out_dir: str | Path,
    resume: bool = False,
    total_env_steps: int | None = None,
    progress: bool = True,
    settings: DistributedConfig | None = None,
    overwrite: bool = False,
) -> int:
    """`curinav train --backend distributed` in one torchrun process: the server
    on rank 0, a rollout worker on every other rank. Returns the exit status."""
    settings = settings or DistributedConfig()
    torch.set_num_threads(1)
    try:
        env = TorchrunEnv.from_environ()
        if env.rank == 0:
            return _run_server(
                config, Path(out_dir), env, settings, resume, total_env_steps, progress, overwrite
            )
        return _run_worker(env, settings)
    except DistributedError as exc:
        raise TrainingError(str(exc)) from None
