"""The value type of ``tools/mutation.py``: one plausible one-line bug.

Kept in its own module so that batch files under ``tools/mutants/`` can
``from mutant import Mutant`` without importing the runner.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Mutant:
    """One plausible bug.

    Attributes:
        name: Short unique name, prefixed by the package.
        files: Candidate source paths (relative to the repo); the first one
            holding ``before`` is mutated.
        before: Exact text replaced (must occur once).
        after: The bug.
        tests: The module's own test files (those that exist are run).
        why: What the bug would do.
        batch: 1 for the first set (the tests were completed against its
            survivors), 2 for a held-out set written afterwards (run blind
            once: 5/12, then its holes were closed), 3 and 4 for further
            held-out sets, each run blind once and reported as it came out
            (3: 7/12, then closed); 5 is a blind set chosen from the source
            alone for issue #15's target, run once (18/21, 2 stale), then its
            survivors were closed; 6 is a second blind set written from the
            source alone by someone who had not read the tests, run once after
            batch 7's hardening (30/36 = 83 %, slowest kill 5.4 s), then its
            survivors were closed; 8 is a third blind set of the same kind,
            run once after that (29/36 = 81 %), its survivors closed
            afterwards; 9 (``tools/mutants/blind_batch9.py``) is a fourth,
            written after batches 10-15, run once (37/40 = 92.5 %). 7 and
            10-15 (``tools/mutants/hardening_*.py``) are *not* blind:
            hardening mutants written by the test authors with the tests in
            view, to find and close holes module by module.
    """

    name: str
    files: tuple[str, ...]
    before: str
    after: str
    tests: tuple[str, ...]
    why: str
    batch: int = 1
