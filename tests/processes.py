"""Which processes are still alive, for tests of compilers and signals (Linux ``/proc``)."""

from __future__ import annotations

import signal
from pathlib import Path


def processes_mentioning(text: str) -> list[str]:
    """Command lines of the processes that contain ``text`` and can still run.

    A zombie, or a process with SIGKILL pending (it dies at its next
    scheduling; a killed compiler's ``cc1`` may still be listed a moment),
    cannot do anything any more and is not counted.
    """
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            status = dict(line.split(":", 1) for line in (entry / "status").read_text().splitlines()
                          if ":" in line)
        except (OSError, NotADirectoryError):
            continue
        killed = any(int(status.get(name, "0").strip(), 16) >> (signal.SIGKILL - 1) & 1
                     for name in ("SigPnd", "ShdPnd"))
        if text in command and "zombie" not in status.get("State", "") and not killed:
            found.append(command)
    return found
