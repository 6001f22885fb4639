"""`curinav bench train --backend distributed`: the distributed backend's env
steps/s at W workers x B robots on this machine, and the parameter server's
capacity (gradient applications per second fed by synthetic workers).

Each measurement is a one-machine torchrun job on loopback (W + 1 processes:
rank 0 the server, the others workers) running ``main`` below. Rank 0 is a
``ParameterServer`` without the evaluator, checkpoints or progress files, and
measures as ``train_bench.bench_setting`` does for the local backend: after
every worker's first update and a warm-up, it reads the counts twice,
``seconds`` apart, and writes them as JSON for the parent. Synthetic workers
push ready-made gradients of the real networks' shapes in a loop (no
simulator, no backward): what one application costs the server, with the RPC
transfer both ways and the worker's weight load.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from contextlib import ExitStack
from dataclasses import dataclass, replace
from pathlib import Path

import torch
import torch.distributed.rpc as rpc

from curinav_ros.learning.train.distributed import (
    SERVER,
    DistributedConfig,
    ParameterServer,
    RemoteStore,
    TorchrunEnv,
    _run_worker,
    init_rpc,
    serve,
)
from curinav_ros.learning.train.shared import build_shared
from curinav_ros.learning.train.torchrun import LoopbackNetworkError, loopback_network
from curinav_ros.model.config import TrainConfig
from curinav_ros.processes import StopRequest

# torchrun without its DNS lookup of this host (curinav_ros/learning/train/torchrun.py)
TORCHRUN = [sys.executable, "-m", "curinav_ros.learning.train.torchrun"]
# Loopback on this machine (SPEC: networking); one torch thread per process.
LOOPBACK_ENV = {"TP_SOCKET_IFNAME": "lo", "GLOO_SOCKET_IFNAME": "lo", "OMP_NUM_THREADS": "1"}


class DistributedBenchError(RuntimeError):
    """The benchmark job failed; the message holds the end of its output."""


@dataclass
class DistributedRate:
    workers: int
    robots_per_worker: int  # 0 for synthetic workers
    seconds: float
    env_steps: int
    updates: int  # gradient applications at the server
    env_steps_per_s: float
    updates_per_s: float


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _run_job(workers: int, args: list[str], timeout_s: float) -> DistributedRate:
    """One torchrun job of ``workers`` + 1 processes on loopback; its rank 0's result."""
    with tempfile.TemporaryDirectory(prefix="curinav-bench-") as tmp:
        result = Path(tmp) / "result.json"
        cmd = [
            *TORCHRUN, "--nnodes", "1", "--nproc-per-node", str(workers + 1),
            "--rdzv-backend", "c10d", "--rdzv-endpoint", f"127.0.0.1:{_free_port()}",
            "--local-addr", "127.0.0.1", "--max-restarts", "0",
            "-m", "curinav_ros.bench.distributed_bench", *args, "--result", str(result),
        ]  # fmt: skip
        env = {**os.environ, **{k: os.environ.get(k, v) for k, v in LOOPBACK_ENV.items()}}
        with ExitStack() as stack:
            # In a namespace with only loopback where the system allows one: torch's
            # c10d store asks the resolver for the name of ::ffff:127.0.0.1.
            try:
                cmd = [*stack.enter_context(loopback_network()), *cmd]
            except LoopbackNetworkError:
                pass
            proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            try:
                output, _ = proc.communicate(timeout=timeout_s)
            except BaseException:  # a timeout or Ctrl-C: torchrun stops its processes on SIGTERM
                proc.terminate()
                proc.communicate(timeout=60)
                raise
        if proc.returncode != 0 or not result.is_file():
            tail = "\n".join(output.splitlines()[-15:])
            raise DistributedBenchError(f"torchrun exited with {proc.returncode}:\n{tail}")
        return DistributedRate(**json.loads(result.read_text()))


def bench_distributed_setting(
    config_path: str | Path,
    workers: int,
    robots_per_worker: int,
    seconds: float = 15.0,
    warmup_s: float = 5.0,
    map_name: str | None = None,
) -> DistributedRate:
    """Env steps/s of ``workers`` rollout workers of ``robots_per_worker`` robots."""
    args = ["--config", str(config_path), "--robots", str(robots_per_worker)]
    args += ["--seconds", str(seconds), "--warmup", str(warmup_s)]
    args += ["--map", map_name] if map_name else []
    return _run_job(workers, args, timeout_s=300.0 + seconds + warmup_s)


def bench_server_capacity(
    config_path: str | Path, workers: int, seconds: float = 10.0, warmup_s: float = 2.0
) -> DistributedRate:
    """Gradient applications/s of the server fed by ``workers`` synthetic workers."""
    args = ["--config", str(config_path), "--synthetic", "--seconds", str(seconds), "--warmup", str(warmup_s)]
    return _run_job(workers, args, timeout_s=300.0 + seconds + warmup_s)


# -- inside the torchrun job -------------------------------------------------------------


def _measure_server(
    env: TorchrunEnv, settings: DistributedConfig, config: TrainConfig, args: argparse.Namespace
) -> None:
    workers = env.world_size - 1
    robots = 0 if args.synthetic else config.run.robots_per_worker
    shared = build_shared(config)
    server = ParameterServer(shared, config, start_index=0)
    serve(server)
    init_rpc(SERVER, env, settings)
    try:
        deadline = time.monotonic() + args.start_timeout
        while server.applied < workers:  # every worker has started and pushed once
            if time.monotonic() > deadline:
                raise DistributedBenchError(
                    f"workers did not push a first update in {args.start_timeout:g} s"
                )
            time.sleep(0.05)
        time.sleep(args.warmup)
        with server.lock:  # counts and applications of the same pushes
            s0, u0, t0 = shared.total("env_steps"), server.applied, time.perf_counter()
        time.sleep(args.seconds)
        with server.lock:
            s1, u1, t1 = shared.total("env_steps"), server.applied, time.perf_counter()
        dt = t1 - t0
        rate = DistributedRate(workers, robots, dt, s1 - s0, u1 - u0, (s1 - s0) / dt, (u1 - u0) / dt)
        Path(args.result).write_text(json.dumps(rate.__dict__))
    finally:
        server.clean_end = True
        shared.request_stop()
        server.wait_for_last_updates(settings.goodbye_wait_s)
        rpc.shutdown(graceful=False)
        serve(None)


def _synthetic_worker(env: TorchrunEnv, settings: DistributedConfig) -> None:
    """Push gradients of the right shapes as fast as the server answers."""
    init_rpc(f"worker{env.rank}", env, settings)
    try:
        with StopRequest().installed() as stop:
            store = RemoteStore(env.rank, settings, stop)
            generator = torch.Generator().manual_seed(env.rank)
            models = {"actor_critic": store.actor_critic, "icm": store.icm}
            grads = {
                part: [1e-3 * torch.randn(p.shape, generator=generator) for p in model.parameters()]
                for part, model in models.items()
                if model is not None
            }
            local_ac = type(store.actor_critic)(store.actor_critic.spec)
            local_icm = type(store.icm)(store.icm.spec) if store.icm is not None else None
            while not store.should_stop():
                for part, part_grads in grads.items():
                    store.apply_gradients(part, part_grads)
                store.pull(local_ac, local_icm)
            store.close()
    finally:
        rpc.shutdown(graceful=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="one process of `curinav bench train --backend distributed`")
    parser.add_argument("--config", required=True)
    parser.add_argument("--map", default=None)
    parser.add_argument("--robots", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--warmup", type=float, default=5.0)
    parser.add_argument("--start-timeout", type=float, default=300.0)
    parser.add_argument("--synthetic", action="store_true")
    parser.add_argument("--result", required=True)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    env = TorchrunEnv.from_environ()
    settings = DistributedConfig()
    if env.rank != 0:
        if args.synthetic:
            _synthetic_worker(env, settings)
            return 0
        return _run_worker(env, settings)
    config = TrainConfig.from_yaml(args.config)
    run = replace(config.run, workers=env.world_size - 1, robots_per_worker=args.robots)
    if args.map:
        run = replace(run, map=args.map)
    config = replace(config, run=run)
    config.validate("bench train --backend distributed")
    _measure_server(env, settings, config, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
