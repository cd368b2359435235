"""What the benchmark scripts say about the machine their figures came from."""

from __future__ import annotations

import os
import platform


def cpu_name() -> str:
    """The CPU's model name (Linux), else what the platform module says."""
    try:
        with open("/proc/cpuinfo") as info:
            line = next(line for line in info if line.startswith("model name"))
        return line.split(":", 1)[1].strip()
    except (OSError, StopIteration):
        return platform.processor() or "unknown CPU"


def machine_line() -> str:
    """Cores and CPU, with the vector units the automaton's kernels can use."""
    flags = ""
    try:
        with open("/proc/cpuinfo") as info:
            flags = next((line for line in info if line.startswith("flags")), "")
    except OSError:
        pass
    units = [unit for unit in ("avx512f", "avx2", "bmi2") if f" {unit}" in flags]
    return f"{os.cpu_count()} cores ({cpu_name()}; {', '.join(units) or 'no AVX'})"
