"""torchrun that names this machine by its ``--local-addr`` instead of asking DNS.

The torchrun agent calls ``socket.getfqdn()`` for the host name it writes
into its status events, at every start and end of a worker group; on a host
whose name has no reverse entry in /etc/hosts that is a DNS query to the
configured resolver. Jobs that must keep their traffic on one machine
(loopback tests, ``curinav bench train --backend distributed``, the README's
loopback example) start torchrun through this module:

    python -m curinav_ros.learning.train.torchrun --local-addr 127.0.0.1 ... -m curinav_ros.cli.main train ...

Everything else is torchrun's own (``torch.distributed.run``), with the same
arguments. Without ``--local-addr`` the name is ``socket.gethostname()``,
which reads the kernel's host name and sends nothing.

That is not the only lookup: torch's c10d store (the rendezvous, and the store
the ranks meet at) names both ends of every connection with getnameinfo(), a
reverse lookup of ``::ffff:127.0.0.1`` that no /etc/hosts answers, so the query
goes to the resolver (C++, out of reach of a Python patch). ``loopback_network``
gives such jobs a network namespace whose only interface is loopback: the query
fails at once, nothing leaves the machine.
"""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager


class LoopbackNetworkError(RuntimeError):
    """This system does not let this user make a network namespace."""


# unshare(1) as root, else in a user namespace of its own (unprivileged).
_UNSHARE_WAYS = (
    (["--net"], ["--net"]),
    (["--user", "--map-root-user", "--net"], ["--user", "--net", "--preserve-credentials"]),
)


@contextmanager
def loopback_network() -> Iterator[list[str]]:
    """A network namespace with only a loopback interface (up), for as long as
    the context lasts. Yields the command prefix that runs a program in it
    (``nsenter``); every program started with the prefix shares the one
    loopback, and nothing they send can leave the machine. Needs unshare,
    nsenter and ip (util-linux, iproute2) and root or unprivileged user
    namespaces; raises LoopbackNetworkError naming what failed."""
    missing = [tool for tool in ("unshare", "nsenter", "ip") if shutil.which(tool) is None]
    if missing:
        raise LoopbackNetworkError(f"loopback network: {', '.join(missing)} not found")
    errors = []
    for make, join in _UNSHARE_WAYS:
        # Popen's exit closes the pipes and waits for the holder.
        with subprocess.Popen(
            ["unshare", *make, "--", "sh", "-c", "ip link set lo up && echo up && exec sleep 2147483647"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        ) as holder:
            if holder.stdout.readline().strip() == "up":
                try:
                    yield ["nsenter", "-t", str(holder.pid), *join, "--"]
                finally:
                    holder.kill()
                return
            why = holder.stderr.read().strip() or f"exit {holder.wait()}"
        errors.append(f"unshare {' '.join(make)}: {why}")
    raise LoopbackNetworkError("loopback network: " + "; ".join(errors))


def local_addr_from_args(argv: Sequence[str]) -> str | None:
    """torchrun's ``--local-addr``, read by torchrun's own parser."""
    from torch.distributed.run import parse_args

    return parse_args(list(argv)).local_addr


def name_without_dns(local_name: str, lookup: Callable[[str], str]) -> Callable[..., str]:
    """A ``socket.getfqdn`` that answers ``local_name`` for this machine (no
    argument, an empty name or the kernel's host name) and leaves other names
    to ``lookup``."""
    host = socket.gethostname()

    def getfqdn(name: str = "") -> str:
        if name in ("", "0.0.0.0", host):
            return local_name
        return lookup(name)

    return getfqdn


def main(argv: Sequence[str] | None = None) -> None:
    args = list(sys.argv[1:] if argv is None else argv)
    socket.getfqdn = name_without_dns(local_addr_from_args(args) or socket.gethostname(), socket.getfqdn)

    from torch.distributed.run import main as torchrun_main

    torchrun_main(args)


if __name__ == "__main__":
    main()
