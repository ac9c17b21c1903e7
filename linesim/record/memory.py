"""Memory that a run's one-shot phases free goes back to the operating system.

pandas keeps text columns in Arrow arrays, which Arrow allocates from its own memory pool
(mimalloc or jemalloc in the wheels).  Those allocators keep freed memory for reuse: good
for a long-lived server, but a run's outputs phase reads each table once (the KPIs a part at
a time, the Parquet row groups, the report's window), so what one step freed stays resident
while the next allocates anew, and the process's peak grows with every step (an 8 h shift:
some 30-50 MiB; with the results store read back for the programs' JSON, more).  Through the
C library's allocator, Arrow's large buffers are mapped and unmapped with the arrays.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["ARROW_POOL_ENV", "arrow_system_pool"]

#: Arrow's own choice of its default pool; a user who set it keeps it.
ARROW_POOL_ENV = "ARROW_DEFAULT_MEMORY_POOL"


@contextmanager
def arrow_system_pool() -> Iterator[None]:
    """Within the block, new Arrow buffers come from the C library's allocator (unless
    :data:`ARROW_POOL_ENV` chooses a pool); every buffer is freed to the pool it came from,
    so the previous default pool is simply restored after it."""
    if os.environ.get(ARROW_POOL_ENV):
        yield
        return
    import pyarrow as pa

    before = pa.default_memory_pool()
    pa.set_memory_pool(pa.system_memory_pool())
    try:
        yield
    finally:
        pa.set_memory_pool(before)
