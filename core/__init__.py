"""visiwalk: vision-aware reactive walking for humanoid robots.

Walk to a goal among polygonal obstacles while keeping a landmark inside the
camera's field of view: a global planner over the landmarks' free space, the
optimal FOV-constrained paths of a differential-drive robot sampled as heading
fields, and a linear walking MPC driven by them (Garcia et al., Humanoids 2013).

The public API is importable from the package root; each name is loaded on
first use (PEP 562), so ``import visiwalk.maps`` does not pull in the planner
or the pattern generator::

    import visiwalk
    world = visiwalk.load_map("maps/examples/garcia2013.yaml")
    walked = visiwalk.walk(world, (0.5, 2.5, -1.7), (-3.0, 0.0, 0.0))
    walked.save("walk.json")

Modules of the root: :mod:`visiwalk.errors`, :mod:`visiwalk.output` (the atomic
writer), :mod:`visiwalk.pipeline` (:func:`walk`), :mod:`visiwalk.metrics`,
:mod:`visiwalk.results` (JSON documents and schemas), :mod:`visiwalk.experiments`
(Section V). Subpackages: :mod:`visiwalk.maps` (map model, file format, free space),
:mod:`visiwalk.planner` (synthesis, heading fields, global planner),
:mod:`visiwalk.pg` (walking pattern generator), :mod:`visiwalk.cli` (the
``visiwalk`` command).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: Version of the package (the one in ``pyproject.toml``).
__version__ = "0.2.0"

#: Public name -> module that defines it (imported on first access).
_EXPORTS: dict[str, str] = {
    "FOV": "visiwalk.maps.types",
    "Footstep": "visiwalk.maps.types",
    "GlobalPlan": "visiwalk.planner.global_planner",
    "HeadingField": "visiwalk.planner.field",
    "InputError": "visiwalk.errors",
    "Map": "visiwalk.maps.model",
    "MapError": "visiwalk.errors",
    "NoPathError": "visiwalk.errors",
    "PlanningError": "visiwalk.errors",
    "Pose2D": "visiwalk.maps.types",
    "SolverError": "visiwalk.errors",
    "VisiwalkError": "visiwalk.errors",
    "Walk": "visiwalk.pipeline",
    "WalkSettings": "visiwalk.pipeline",
    "WholeBodyError": "visiwalk.errors",
    "load_map": "visiwalk.maps.io",
    "optimal_path": "visiwalk.planner.optimal_path",
    "plan": "visiwalk.planner.global_planner",
    "simulate": "visiwalk.pg.walk",
    "walk": "visiwalk.pipeline",
    "walk_metrics": "visiwalk.metrics",
    "run_paper": "visiwalk.experiments",
}

__all__ = [
    "FOV",
    "Footstep",
    "GlobalPlan",
    "HeadingField",
    "InputError",
    "Map",
    "MapError",
    "NoPathError",
    "PlanningError",
    "Pose2D",
    "SolverError",
    "VisiwalkError",
    "Walk",
    "WalkSettings",
    "WholeBodyError",
    "load_map",
    "optimal_path",
    "plan",
    "run_paper",
    "simulate",
    "walk",
    "walk_metrics",
    "__version__",
]

if TYPE_CHECKING:  # static checkers and IDEs see the real objects
    from visiwalk.errors import (
        InputError,
        MapError,
        NoPathError,
        PlanningError,
        SolverError,
        VisiwalkError,
        WholeBodyError,
    )
    from visiwalk.experiments import run_paper
    from visiwalk.maps.io import load_map
    from visiwalk.maps.model import Map
    from visiwalk.maps.types import FOV, Footstep, Pose2D
    from visiwalk.metrics import walk_metrics
    from visiwalk.pg.walk import simulate
    from visiwalk.pipeline import Walk, WalkSettings, walk
    from visiwalk.planner.field import HeadingField
    from visiwalk.planner.global_planner import GlobalPlan, plan
    from visiwalk.planner.optimal_path import optimal_path


def __getattr__(name: str) -> Any:
    """Import a public name on first access (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'visiwalk' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
