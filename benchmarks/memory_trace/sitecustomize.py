"""
Trace one node's Python allocations in a soak (``benchmarks/soak.py --trace NODE``).

Python imports ``sitecustomize`` at start-up from the first folder of ``sys.path`` that
has one; the soak puts this folder first on ``PYTHONPATH`` of the graph it launches. In
the process whose executable is named ``PBD_TRACE_NODE`` (the console script's name:
``executor``, ``world``, ...) it starts ``tracemalloc`` with ``PBD_TRACE_FRAMES`` frames
and writes a snapshot to ``PBD_TRACE_DIR/snapshot-<n>.pickle`` every
``PBD_TRACE_PERIOD`` seconds, numbered from 0. Every other process is left alone (the
system's own sitecustomize, if any, is not run in the traced run: it only installs a
crash reporter). Benchmark code: the nodes know nothing of it.
"""
import os
import sys

if os.path.basename(sys.argv[0] if sys.argv else "") == os.environ.get("PBD_TRACE_NODE"):
    import threading
    import tracemalloc

    def _snapshots(folder: str, period: float) -> None:
        os.makedirs(folder, exist_ok=True)
        n = 0
        while True:
            threading.Event().wait(period)
            tracemalloc.take_snapshot().dump(os.path.join(folder, f"snapshot-{n:04d}.pickle"))
            n += 1

    tracemalloc.start(int(os.environ.get("PBD_TRACE_FRAMES", "6")))
    threading.Thread(target=_snapshots, args=(os.environ["PBD_TRACE_DIR"],
                                              float(os.environ.get("PBD_TRACE_PERIOD", "30"))),
                     daemon=True, name="pbd-trace").start()
