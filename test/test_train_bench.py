"""`curinav bench train` smoke run: real worker processes, tiny budget, no timing assertions."""

from __future__ import annotations

import math
from dataclasses import replace

from curinav_ros.bench.train_bench import bench_setting
from curinav_ros.learning.config import TrainConfig
from curinav_ros.resources import config_dir


def test_bench_train_smoke():
    config = TrainConfig.from_yaml(config_dir() / "train" / "icm_entropy.yaml")
    config = replace(config, a3c=replace(config.a3c, rollout_steps=5))
    rate = bench_setting(config, workers=1, robots_per_worker=2, seconds=0.5, warmup_s=0.0)
    assert rate.workers == 1 and rate.robots_per_worker == 2
    assert rate.seconds > 0
    for value in (rate.env_steps_per_s, rate.updates_per_s):
        assert math.isfinite(value) and value > 0
    assert rate.env_steps > 0 and rate.updates > 0
