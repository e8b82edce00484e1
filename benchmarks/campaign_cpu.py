"""Where the CPU of a 2-worker campaign goes, and the speed-up over 1 worker that it allows.

Issue 13 asks for a campaign on 2 workers >= 1.8x faster than on 1. With
``--workers 1`` the walks run in the command's own process; with 2 the
command starts a Dask ``LocalCluster``: a fork server (which imports the
walking code once for the workers), two worker processes (each with an event
loop thread beside the thread that runs the walks) and, in the command, the
scheduler and the client. On a machine with as many cores as workers, every
CPU second of those extra parts is taken from the walks, so the 2-worker wall
time cannot be below (CPU of the whole 2-worker run) / (cores), and the
speed-up cannot exceed ``cpu_1 / (cpu_2 / cores)`` (the 1-worker run is one
busy thread: its wall time on an idle machine is its CPU time).

This script runs the campaign of ``benchmarks/campaign.py`` (tick noise, two
settings, ``--seeds`` seeds each) once on 1 worker and once on 2, in a fresh
output folder each time (the cache warmed first, untimed), samples the CPU
time of every process of the command's process tree and of each of their
threads from ``/proc`` every 50 ms (Linux only), and prints per part: the
command's main thread, its other threads (scheduler and client), the fork
server, each worker's walk thread and its other threads.

Run: python benchmarks/campaign_cpu.py [--seeds N]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from campaign import SPEC, command  # noqa: E402

TICKS = os.sysconf("SC_CLK_TCK")
_CHILD_ROLE = {"command": "child", "child": "grandchild"}


def _parent(pid: int) -> int | None:
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return None


def _thread_cpu(pid: int) -> dict[int, float]:
    """CPU seconds (user + system) of each thread of ``pid`` now."""
    times = {}
    try:
        threads = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return times
    for thread in threads:
        try:
            fields = Path(f"/proc/{pid}/task/{thread}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        times[int(thread)] = (int(fields[11]) + int(fields[12])) / TICKS
    return times


def sampled_run(arguments: list[str], env: dict) -> tuple[float, dict[int, tuple[str, dict[int, float]]]]:
    """Wall time of a command and, per process of its tree, ``(role, CPU per thread)``.

    Roles: ``command`` (the process started), ``child`` of it (the fork server
    and the resource tracker) and ``grandchild`` (the workers forked by the fork server).
    """
    started = time.perf_counter()
    process = subprocess.Popen(arguments, env=env, stdout=subprocess.DEVNULL)
    roles = {process.pid: "command"}
    seen: dict[int, dict[int, float]] = {}
    while process.poll() is None:
        for entry in os.listdir("/proc"):
            if entry.isdigit() and int(entry) not in roles:
                parent = _parent(int(entry))
                if parent in roles:
                    roles[int(entry)] = _CHILD_ROLE.get(roles[parent], "other")
        for pid in roles:
            for thread, cpu in _thread_cpu(pid).items():
                seen.setdefault(pid, {})[thread] = max(cpu, seen.get(pid, {}).get(thread, 0.0))
        time.sleep(0.05)
    wall = time.perf_counter() - started
    return wall, {pid: (roles[pid], threads) for pid, threads in seen.items()}


def report(name: str, wall: float, processes: dict) -> float:
    """Print the CPU by part; return the total CPU (s)."""
    total = 0.0
    print(f"== {name}: wall {wall:.2f} s")
    for pid, (role, threads) in sorted(processes.items()):
        main = threads.get(pid, 0.0)
        others = sum(cpu for thread, cpu in threads.items() if thread != pid)
        busiest = max((cpu for thread, cpu in threads.items() if thread != pid), default=0.0)
        total += main + others
        if main + others >= 0.01:
            print(f"  {role:<10} pid {pid:>7}: main thread {main:6.2f} s, other threads {others:6.2f} s "
                  f"(busiest {busiest:.2f} s)")
    print(f"  total CPU {total:.2f} s")
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    options = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="visiwalk-cpu-"))
    env = dict(os.environ, VISIWALK_CACHE_DIR=str(scratch / "cache"))
    spec = scratch / "spec.yaml"
    spec.write_text(SPEC.format(seeds=options.seeds))
    base = [*command(), "campaign", str(spec), "--quiet"]
    subprocess.run([*base, "-o", str(scratch / "warm"), "--workers", "1"], check=True,
                   env=dict(env, VISIWALK_COMPILE="foreground"), stdout=subprocess.DEVNULL)
    cores = os.cpu_count() or 1
    print(f"load average before: {os.getloadavg()[0]:.2f}; {cores} CPUs")
    wall_1, one = sampled_run([*base, "-o", str(scratch / "one"), "--workers", "1"], env)
    cpu_1 = report("1 worker (in this process)", wall_1, one)
    wall_2, two = sampled_run([*base, "-o", str(scratch / "two"), "--workers", "2"], env)
    cpu_2 = report("2 workers (LocalCluster)", wall_2, two)
    floor = cpu_2 / cores  # binding when the machine has no more cores than workers
    print(f"speed-up measured {wall_1 / wall_2:.2f}x; on an idle machine the 1-worker run takes its CPU "
          f"time ({cpu_1:.2f} s, one thread) and the 2-worker run at least its CPU time over {cores} cores "
          f"({floor:.2f} s): at most {cpu_1 / floor:.2f}x")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
