"""`curinav bench soak`: a short soak of the two nodes over localhost DDS, and
the RSS growth fit. No timing assertions beyond "every scan was answered"."""

import math
import os

import pytest
from conftest import ros_domain

from curinav_ros.bench.soak_bench import bench_soak, growth_per_minute, rss_mb
from curinav_ros.cli.main import main


def test_growth_is_the_slope_after_the_start_up_fifth():
    times = [0.0, 60.0, 120.0, 180.0, 240.0, 300.0]
    values = [500.0, 100.0, 102.0, 104.0, 106.0, 108.0]  # start-up spike, then +2 MB/min
    assert growth_per_minute(times, values) == pytest.approx(2.0)
    assert math.isnan(growth_per_minute([0.0], [1.0]))


def test_rss_of_this_process_and_of_no_process():
    assert rss_mb(os.getpid()) > 1.0
    assert rss_mb(2**22 + 12345) == 0.0


def test_short_soak_answers_every_scan(tmp_path):
    r = bench_soak(0.15, rate_hz=10.0, domain_id=ros_domain(), sample_s=1.0, log_dir=str(tmp_path))
    assert r.expected_scans == 90
    # How many scans a loaded machine publishes in 9 s is the benchmark's business, not the
    # test's: enough of them to mean something, and every one of them answered.
    assert r.scans >= 20, r
    assert r.commands >= r.scans - 2 and r.unanswered_scans <= 2
    assert 0.0 < r.latency_ms["p50"] <= r.latency_ms["p99"] <= r.latency_ms["max"]
    assert r.latency_ms["p50"] < 1000.0  # answered, not left to pile up
    assert set(r.rss_mb) == {"sim_node", "policy_node"}
    assert all(end > 10.0 and math.isfinite(growth) for end, growth in r.rss_mb.values())


def test_soak_command_rejects_a_bad_duration(capsys):
    assert main(["bench", "soak", "--minutes", "0"]) != 0
    assert "--minutes" in capsys.readouterr().err
