"""Where a benchmark ran: the CPU, its cores, the threads each builder used, the software.

Timings only mean something next to this, and only as ratios within one run: the machine in
this project has 2 cores shared with other work, so absolute times vary from run to run.
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

import numpy as np


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def describe(embree_threads: int = 0) -> dict:
    from ploc.reference.tools.metrics.traversal import backend

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    openmp = int(os.environ.get("OMP_NUM_THREADS", cores) or cores)
    return {
        "cpu": cpu_model(),
        "cores": cores,
        "threads": {"ploc and baselines (numpy)": 1, "native (OpenMP)": openmp, "embree": embree_threads or cores},
        "traversal": backend()[0],
        "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY", "default"),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "date": time.strftime("%Y-%m-%d %H:%M %Z"),
    }


def caption(machine: dict) -> str:
    """One line for plots and tables."""
    threads = machine["threads"]
    return (f"{machine['cpu']}, {machine['cores']} cores; numpy builders 1 thread, native (OpenMP) "
            f"{threads['native (OpenMP)']}, Embree {threads['embree']}; rays traced by {machine['traversal']}; "
            f"{machine['date']}")
