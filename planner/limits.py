"""Sizes of the probabilistic roadmap, in milestones: the default and the largest accepted.

A module of its own (no import) so that :mod:`visiwalk.walk_settings`, which
checks them, does not import the planner (OMPL, SciPy, Shapely).
"""

from __future__ import annotations

#: Default number of roadmap milestones.
DEFAULT_ROADMAP_SIZE = 2000
#: Largest roadmap the pipeline and the command line accept.
ROADMAP_SIZE_MAX = 200_000

__all__ = ["DEFAULT_ROADMAP_SIZE", "ROADMAP_SIZE_MAX"]
