"""
Claim a free ROS_DOMAIN_ID on this machine, with a lock file that others respect.

One mechanism for every program here that starts a graph of its own: the test
sessions (tests/conftest.py), the console's screenshot script and the hostile probe
(benchmarks/hostile_probe.py). A domain is taken by an exclusive, non-blocking
``flock`` on /tmp/pbd-ros-domain-<id>.lock, held until the process ends, so two runs at
once on this machine never share a domain (and never see each other's nodes).
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path
import tempfile

# Domains 1..101 are valid with every RMW on Linux (0 is everyone's default: not used).
DOMAINS = range(1, 102)
_held: list = []    # the lock files held (open) until this process ends


def claim_ros_domain(first: int | None = None) -> int:
    """
    Lock and return a free ROS_DOMAIN_ID, trying ``first`` (default: pid-dependent) first.

    The lock is held until this process ends; a domain this process holds already is
    not free (flock locks of two opens of one file conflict).
    """
    start = (os.getpid() if first is None else first - DOMAINS[0]) % len(DOMAINS)
    for k in range(len(DOMAINS)):
        domain = DOMAINS[(start + k) % len(DOMAINS)]
        handle = open(Path(tempfile.gettempdir()) / f"pbd-ros-domain-{domain}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _held.append(handle)
        return domain
    raise RuntimeError("every ROS domain 1..101 is locked by another run on this machine")
