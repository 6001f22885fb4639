"""DDS domain leases (ros/domains.py): a bound port marks a domain used, a lock keeps two
leases apart, ids stay in 0..101; this run's own domains come from CURINAV_TEST_DOMAIN."""

from __future__ import annotations

import os
import random
import socket
import subprocess
import sys

import pytest
from conftest import ros_domain

from curinav_ros.ros.domains import (
    MAX_DOMAIN,
    DomainError,
    bound_udp_ports,
    check_domain,
    domain_in_use,
    domain_ports,
    lease_domains,
)


def test_ports_of_a_domain_are_fast_dds_default_mapping() -> None:
    assert domain_ports(0)[0] == 7400 and domain_ports(1)[0] == 7650 and len(domain_ports(5)) == 250
    assert domain_ports(MAX_DOMAIN)[-1] < 33000


def test_a_bound_udp_port_marks_its_domain_used(tmp_path) -> None:
    lease = lease_domains(1, lock_dir=tmp_path)
    (d,) = lease.domains
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", domain_ports(d)[0] + 11))  # a participant's unicast port
        assert s.getsockname()[1] in bound_udp_ports()
        assert domain_in_use(d)
        lease.release()
        # every start but d's is taken by lock: the only candidate left is bound, so none is free
        others = [lease_domains(1, first=k, lock_dir=tmp_path) for k in range(1, MAX_DOMAIN + 1) if k != d]
        with pytest.raises(DomainError, match="no 1 free"):
            lease_domains(1, lock_dir=tmp_path)
        for o in others:
            o.release()
    assert not domain_in_use(d, ports=set())


def test_a_leased_domain_is_not_leased_again_by_another_process(tmp_path) -> None:
    lease = lease_domains(2, lock_dir=tmp_path, rng=random.Random(1))
    a, b = lease.domains
    assert b == a + 1 and 1 <= a and b <= MAX_DOMAIN
    code = (
        "import sys; from curinav_ros.ros.domains import lease_domains, DomainError\n"
        f"try:\n    lease_domains(1, first={a}, lock_dir={str(tmp_path)!r})\n"
        "except DomainError as e:\n    print(e); sys.exit(3)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 3 and f"ROS domain {a} is leased by another process" in res.stdout, res
    for seed in range(20):  # a free pick never lands on a leased domain
        other = lease_domains(1, lock_dir=tmp_path, rng=random.Random(seed))
        assert not set(other.domains) & {a, b}
        other.release()
    lease.release()
    again = lease_domains(1, first=a, lock_dir=tmp_path)  # released: free again
    again.release()


def test_domain_ids_outside_0_to_101_are_refused() -> None:
    assert check_domain(0) == 0 and check_domain(101) == 101
    for bad in (-1, 102, 232):
        with pytest.raises(DomainError, match=f"ROS domain id {bad} is outside 0..101"):
            check_domain(bad)


def test_this_run_has_its_own_domains() -> None:
    """conftest leased them; ROS_DOMAIN_ID of everything started here is the first."""
    a, b = ros_domain(0), ros_domain(1)
    assert b == a + 1 and 0 <= a and b <= MAX_DOMAIN
    assert os.environ["ROS_DOMAIN_ID"] == str(a)
    wanted = os.environ.get("CURINAV_TEST_DOMAIN", "")
    if wanted:
        assert a == int(wanted)
    else:
        assert a != 0
    code = f"from curinav_ros.ros.domains import lease_domains; lease_domains(1, first={a})"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode != 0 and "leased by another process" in res.stderr  # held for the whole run


def test_two_suites_started_together_get_different_domains(tmp_path) -> None:
    """Two pytest runs at once (each a tiny suite that prints its domains) never share one."""
    (tmp_path / "conftest.py").write_text(
        (__import__("pathlib").Path(__file__).parent / "conftest.py").read_text()
    )
    (tmp_path / "test_one.py").write_text(
        "import time\nfrom conftest import ros_domain\n"
        "def test_show():\n    print('DOMAINS', ros_domain(0), ros_domain(1))\n    time.sleep(2)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "CURINAV_TEST_DOMAIN"}
    cmd = [sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider", "-p", "no:randomly",
           str(tmp_path / "test_one.py")]
    procs = [subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE, text=True) for _ in "ab"]
    seen = []
    for p in procs:
        out, _ = p.communicate(timeout=120)
        assert p.returncode == 0, out
        (line,) = [ln for ln in out.splitlines() if ln.startswith("DOMAINS")]
        seen += [int(x) for x in line.split()[1:]]
    assert len(seen) == len(set(seen)) == 4, seen
    assert ros_domain(0) not in seen and ros_domain(1) not in seen


def test_replay_help_says_it_joins_no_graph_unless_given_a_domain(capsys: pytest.CaptureFixture[str]) -> None:
    from curinav_ros.cli.main import main

    with pytest.raises(SystemExit):
        main(["replay", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--domain N" in text and "never on domain 0 or $ROS_DOMAIN_ID" in text, text
