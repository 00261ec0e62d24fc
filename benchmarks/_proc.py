"""/proc readings of other processes (the tracing workers) for the benchmarks."""

from __future__ import annotations

import os


def proc_field(pid, name):
    """/proc/<pid>/stat (utime + stime, s) or a /proc/<pid>/status field; None if gone."""
    try:
        if name == "cpu":
            fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        for line in open(f"/proc/{pid}/status"):
            if line.startswith(name + ":"):
                return int(line.split()[1]) / 1024  # kB -> MiB
    except OSError:
        return None
    return None
