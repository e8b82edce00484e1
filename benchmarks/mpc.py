"""Whole MPC iteration time per solver, and its ratio to bare daqp solves of the same QPs.

A closed-loop straight walk at 0.2 m/s (the HerdtOnline 0.2 0 0 case), a
curved Eq. 6 reference (coupled Hessian) and the paper scene's heading field
(field lookup, FOV bounds) are run with every solver; every iteration
(references, orientation QP, position QP, build + solve) is timed. In the
same run, each position QP is exported as dense numpy matrices and solved by
the daqp Python package directly (the "bare" solve), after the loop so that
it does not disturb the timed iterations; ``ratio`` is the iteration over the
bare position solve (issue 10's measure), ``ratio_both`` over the bare
solves of both QPs of the same iteration (issue 13's). Accuracy: the largest footstep
deviation from the daqp walk.

With ``--obstacles`` the generator keeps its footsteps and CoM in convex
free regions (``pg/obstacles.py``) of a scene with two walls along the
straight walk (y = ±0.75 m) and a post beside the curved one: the position QP
then has the region rows (and the bare daqp solve solves that larger QP).

Usage: python benchmarks/mpc.py [--iterations N] [--solvers daqp qpoases ...] [--no-compile] [--obstacles]
Last line: ``mpc_iteration_median_us <value>`` for the default solver (straight walk).
"""

from __future__ import annotations

import argparse
import math
import os
import time
from ctypes import c_int

import daqp
import numpy as np

from visiwalk.errors import SolverError
from visiwalk.maps.types import Pose2D
from visiwalk.pg import qp as qp_module
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.records import ROW_FIELDS
from visiwalk.pg.reference import (
    ConstantReference,
    FieldLookup,
    FieldReference,
    linearized_heading,
    linearized_velocity_reference,
)


class CurvedReference:
    mode = "nonholonomic"

    def __init__(self, horizon):
        self.horizon = horizon

    def orientation(self, predicted_xy, trunk_yaw):
        return linearized_heading(0.0, (0.0, 0.25), (0.0, 0.0), predicted_xy, trunk_yaw)

    def velocity(self, trunk_prediction):
        return linearized_velocity_reference(0.0, (0.0, 0.25), 0.2, (0.0, 0.0), self.horizon)


def bare_daqp_seconds(matrices: qp_module.QPMatrices, repeats: int = 5) -> float:
    upper = np.minimum(matrices.uba, 1e30)
    lower = np.maximum(matrices.lba, -1e30)
    sense = np.zeros(len(upper), dtype=c_int)
    hessian = np.ascontiguousarray(matrices.H)
    constraint = np.ascontiguousarray(matrices.A)
    best = []
    for _ in range(repeats):
        started = time.perf_counter()
        daqp.solve(hessian, matrices.g, constraint, upper, lower, sense)
        best.append(time.perf_counter() - started)
    return float(np.median(best))


_FIELD = None


def paper_field():
    """The paper scene's heading field (goal (-3, 0), landmark at the origin, FOV 45 deg)."""
    global _FIELD
    if _FIELD is None:
        from visiwalk.maps.types import FOV
        from visiwalk.planner.field import HeadingField

        _FIELD = HeadingField.compute(goal=(-3.0, 0.0, 0.0), fov=FOV.symmetric(math.radians(45.0)),
                                      landmark=(0.0, 0.0), extent=(-4.5, 2.0, -2.0, 4.0),
                                      resolution=0.02)
    return _FIELD


def benchmark_obstacles(parameters: WalkingParameters):
    """Walls along the straight walk and a post beside the curved one, as region builders."""
    from shapely.geometry import Point, box

    from visiwalk.maps.regions import RegionBuilder
    from visiwalk.pg.obstacles import COM_ROWS, FOOT_ROWS, ObstacleAvoidance

    shapes = [box(-2.0, 0.75, 12.0, 1.0), box(-2.0, -1.0, 12.0, -0.75), Point(2.0, -0.5).buffer(0.2)]
    bounds = (-6.0, -6.0, 14.0, 6.0)
    half_diagonal = math.hypot(parameters.foot_length, parameters.foot_width) / 2.0
    return ObstacleAvoidance(RegionBuilder(shapes, bounds, half_diagonal, rows=FOOT_ROWS),
                             RegionBuilder(shapes, bounds, 0.3, rows=COM_ROWS))


def run(solver: str, reference_name: str, iterations: int, compiled: bool, obstacles: bool = False):
    parameters = WalkingParameters()
    extra = {"obstacles": benchmark_obstacles(parameters)} if obstacles else {}
    if reference_name == "field":
        field = paper_field()
        lookup = FieldLookup(field)
        generator = PatternGenerator(parameters, Pose2D(0.5, 2.5, -1.7), solver, "right",
                                     landmark=field.landmark,
                                     fov_half_angle=field.fov.half_angle, compiled=compiled, **extra)
    else:
        generator = PatternGenerator(parameters, Pose2D(0.0, 0.0, 0.0), solver, "left",
                                     compiled=compiled, **extra)
    reference = (ConstantReference(0.2, 0.0, 0.0, parameters) if reference_name == "straight"
                 else CurvedReference(parameters.horizon))
    totals, saved, saved_orientation, statuses = [], [], [], set()
    zeros = np.zeros(3)
    for _ in range(iterations):
        if reference_name == "field":
            # the field lookup is part of the iteration (preparation_time)
            started = time.perf_counter()
            guidance = lookup.guidance(*generator.com_xy, 0.2)
            reference = FieldReference(guidance, zeros, parameters.horizon)
            generator.advance(reference, zeros, time.perf_counter() - started)
        else:
            generator.advance(reference)
        record = generator.log.rows[-1]
        totals.append(record[ROW_FIELDS.index("total_time")])
        statuses.add(record[ROW_FIELDS.index("position_status")])
        saved.append(generator.position_qp.parameters.copy())
        saved_orientation.append(generator.orientation_qp.parameters.copy())
    # Bare solves after the loop, so that they do not disturb the timed iterations.
    qp = generator.position_qp
    bares = [bare_daqp_seconds(qp.matrices(parameters)) for parameters in saved]
    orientation = generator.orientation_qp
    bares_orientation = [bare_daqp_seconds(orientation.matrices(values)) for values in saved_orientation]
    footsteps = np.array([generator.known[step][:2] for step in sorted(generator.known)])
    return (np.array(totals[20:]), np.array(bares[20:]), np.array(bares_orientation[20:]), footsteps,
            statuses)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=300)
    parser.add_argument("--solvers", nargs="+",
                        default=["daqp", "qpoases", "proxqp", "highs", "osqp", "qrqp"])
    parser.add_argument("--no-compile", action="store_true",
                        help="evaluate the QP data with CasADi's virtual machine instead of compiled C")
    parser.add_argument("--obstacles", action="store_true",
                        help="footsteps and CoM in convex free regions (pg/obstacles.py) of a walled scene")
    args = parser.parse_args()
    # compiled code from the first timed iteration (a cache miss compiles now, not mid-run)
    os.environ.setdefault("VISIWALK_COMPILE", "foreground")
    default_median = None
    for reference_name in ("straight", "curved", "field"):
        reference_steps = None
        print(f"== {reference_name} reference, {args.iterations} iterations (first 20 discarded)")
        print(f"{'solver':<9} {'median_us':>10} {'p90_us':>9} {'bare_daqp_us':>13} {'ratio':>6} "
              f"{'bare_both_us':>13} {'ratio_both':>10} {'max_footstep_dev_m':>19}  status")
        for solver in args.solvers:
            try:
                totals, bares, bares_orientation, steps, statuses = run(
                    solver, reference_name, args.iterations, not args.no_compile, args.obstacles)
            except SolverError as error:
                print(f"{solver:<9} failed: {error}")
                continue
            if reference_steps is None:
                reference_steps = steps
            count = min(len(steps), len(reference_steps))
            deviation = float(np.max(np.abs(steps[:count] - reference_steps[:count])))
            median = float(np.median(totals)) * 1e6
            p90 = float(np.percentile(totals, 90)) * 1e6
            bare_median = float(np.median(bares)) * 1e6
            both_median = float(np.median(bares + bares_orientation)) * 1e6
            print(f"{solver:<9} {median:10.1f} {p90:9.1f} {bare_median:13.1f} {median / bare_median:6.2f} "
                  f"{both_median:13.1f} {median / both_median:10.2f} "
                  f"{deviation:19.2e}  {','.join(sorted(statuses))[:40]}")
            if solver == qp_module.DEFAULT_SOLVER and reference_name == "straight":
                default_median = median
    if default_median is None:
        print(f"({qp_module.DEFAULT_SOLVER} not run: no default-solver line)")
        return
    print(f"mpc_iteration_median_us {default_median:.1f}")


if __name__ == "__main__":
    main()
