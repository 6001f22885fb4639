"""DDS domain ids that nobody else on this machine is using (the tests, ``curinav replay``).

Fast DDS, the rmw of this package, gives a participant on domain ``d`` UDP ports in
``7400 + 250 * d`` ... ``7400 + 250 * d + 249`` (the RTPS default port mapping: base 7400,
domain gain 250, participant gain 2). A domain none of whose ports is bound on this host
(``/proc/net/udp``, ``/proc/net/udp6``) has no participant here. A lease also holds an
exclusive lock on ``<lock_dir>/curinav-dds-domain-<d>.lock`` for as long as the process
lives, so two leases taken at the same moment, before either has a participant, never
pick the same domain.

Valid ids are 0..101: on Linux, with the default ports, a higher domain's ports run into
the ephemeral port range (32768 and up). Domain 0 is every ROS user's default graph and
is never leased.
"""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path

MAX_DOMAIN = 101
PORT_BASE = 7400
DOMAIN_GAIN = 250


class DomainError(RuntimeError):
    """No free domain, or a requested one that is invalid or taken."""


def domain_ports(domain: int) -> range:
    """The UDP ports Fast DDS may bind for a participant on ``domain``."""
    start = PORT_BASE + DOMAIN_GAIN * domain
    return range(start, start + DOMAIN_GAIN)


def bound_udp_ports(tables: Sequence[str] = ("/proc/net/udp", "/proc/net/udp6")) -> set[int]:
    """Local ports of every UDP socket on this host (all users: /proc lists them all)."""
    ports: set[int] = set()
    for table in tables:
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) > 1 and ":" in fields[1]:
                ports.add(int(fields[1].rsplit(":", 1)[1], 16))
    return ports


def domain_in_use(domain: int, ports: Iterable[int] | None = None) -> bool:
    """True when a port of ``domain`` is bound on this host (some participant is on it)."""
    bound = set(bound_udp_ports() if ports is None else ports)
    return any(p in bound for p in domain_ports(domain))


def check_domain(domain: int) -> int:
    """``domain`` if it is a valid id (0..101), else a DomainError naming it."""
    if not 0 <= domain <= MAX_DOMAIN:
        raise DomainError(f"ROS domain id {domain} is outside 0..{MAX_DOMAIN} (Linux, default DDS ports)")
    return domain


class DomainLease:
    """Domains held by this process: their lock files stay locked until :meth:`release` or exit."""

    def __init__(self, domains: list[int], fds: list[int]) -> None:
        self.domains = domains
        self._fds = fds

    def release(self) -> None:
        for fd in self._fds:
            os.close(fd)
        self._fds = []

    def __repr__(self) -> str:
        return f"DomainLease({self.domains})"


def _lock(domain: int, lock_dir: Path) -> int | None:
    path = lock_dir / f"curinav-dds-domain-{domain}.lock"
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return fd


def lease_domains(
    count: int = 1,
    *,
    first: int | None = None,
    lock_dir: str | Path | None = None,
    rng: random.Random | None = None,
) -> DomainLease:
    """``count`` consecutive domains for this process alone.

    ``first`` given: exactly ``first`` .. ``first + count - 1`` (a DomainError if one is
    invalid or leased by another process; being bound by a participant is allowed, as the
    caller asked for it). Otherwise a random free run of ``count`` ids in 1..101, none bound
    on this host, none leased.
    """
    lock_path = Path(lock_dir) if lock_dir is not None else Path(tempfile.gettempdir())
    if first is not None:
        wanted = [check_domain(d) for d in range(first, first + count)]
        candidates = [wanted]
    else:
        starts = list(range(1, MAX_DOMAIN - count + 2))
        (rng or random.Random()).shuffle(starts)
        bound = bound_udp_ports()
        runs = [list(range(s, s + count)) for s in starts]
        candidates = [run for run in runs if not any(domain_in_use(d, bound) for d in run)]
    for domains in candidates:
        fds: list[int] = []
        for d in domains:
            fd = _lock(d, lock_path)
            if fd is None:
                break
            fds.append(fd)
        if len(fds) == len(domains):
            if first is None and any(domain_in_use(d) for d in domains):  # taken meanwhile
                for fd in fds:
                    os.close(fd)
                continue
            return DomainLease(domains, fds)
        for fd in fds:
            os.close(fd)
        if first is not None:
            raise DomainError(
                f"ROS domain {domains[len(fds)]} is leased by another process "
                f"({lock_path}/curinav-dds-domain-{domains[len(fds)]}.lock)"
            )
    raise DomainError(f"no {count} free consecutive ROS domain ids in 1..{MAX_DOMAIN} on this host")
