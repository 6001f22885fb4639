"""torchrun that names this machine by its ``--local-addr`` instead of asking DNS.

The torchrun agent calls ``socket.getfqdn()`` for the host name it writes
into its status events, at every start and end of a worker group; on a host
whose name has no reverse entry in /etc/hosts that is a DNS query to the
configured resolver. Jobs that must keep their traffic on one machine
(loopback tests, ``curinav bench train --backend distributed``, the README's
loopback example) start torchrun through this module:

    python -m curinav_ros.learning.torchrun --local-addr 127.0.0.1 ... -m curinav_ros.cli.main train ...

Everything else is torchrun's own (``torch.distributed.run``), with the same
arguments. Without ``--local-addr`` the name is ``socket.gethostname()``,
which reads the kernel's host name and sends nothing.
"""

from __future__ import annotations

import socket
import sys
from collections.abc import Callable, Sequence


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
