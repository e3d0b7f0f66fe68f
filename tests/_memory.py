"""The address-space bound of the in-process hostile cases (``tests/hostile``): one definition.

A bounded call may take :data:`MEMORY_HEADROOM` above what the test process holds: far above
a run's needs, far below what an unbounded read or allocation asks for, which then fails
with a MemoryError instead of taking the machine.
"""

from __future__ import annotations

#: Address space a bounded call may take above what the process holds in [bytes].
MEMORY_HEADROOM = 3 << 30


def address_space() -> int:
    """This process's address space in [bytes] (VmSize; 0 where /proc does not say)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0
