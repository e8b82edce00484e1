"""What calling daqp directly, with a persistent workspace, would save per MPC iteration (measurement only).

Issue 13's target is an MPC iteration <= 1.6x the bare daqp solves of its two
QPs (``benchmarks/mpc.py``, column ``ratio_both``). This script measures, in
one run and on the same QPs, the options to get there by changing how daqp is
called (the generator itself is not changed):

* ``casadi``: the generator's solve times through CasADi's conic interface
  (``position_solve`` / ``orientation_solve`` of the iteration records);
* ``bare``: the benchmark's baseline, a cold ``daqp.solve`` of the dense
  matrices (exactly as in ``benchmarks/mpc.py``);
* ``model_warm``: one ``daqp.Model`` per QP, ``update`` of all data then
  ``solve``, warm-started from the previous iteration's working set (the
  Python call time, of which the ``update`` call, which refactorises, and
  daqp's own C solve time);
* ``cold C setup``, ``C solve``: daqp's own C times of the cold ``bare`` solve;
* ``model_fb``: ``update`` of the gradient and bounds only, i.e. the
  factorisation of the Hessian and of the constraints reused. That is only
  *valid* when H and A do not change along the walk: the script prints whether
  they do (in the field scene both change at every iteration, the Hessian
  through the linearised heading of the reference, the constraint matrix
  through the foot yaws).

With ``--deviation`` it also re-runs the walks closed-loop with the QPs solved
by the daqp package (cold, and warm-started) and prints the largest footstep
and CoM deviation from the CasADi walk.

Usage: python benchmarks/daqp_workspace.py [--iterations N] [--deviation]
"""

from __future__ import annotations

import argparse
import os
import time
from ctypes import c_int

import daqp
import numpy as np
from mpc import CurvedReference, bare_daqp_seconds, paper_field

from visiwalk.maps.types import Pose2D
from visiwalk.pg import qp as qp_module
from visiwalk.pg.generator import PatternGenerator
from visiwalk.pg.parameters import WalkingParameters
from visiwalk.pg.records import ROW_FIELDS
from visiwalk.pg.reference import ConstantReference, FieldLookup, FieldReference

_BIG = 1e30  # daqp's "no bound" (the benchmark's clip)


def dense(matrices: qp_module.QPMatrices):
    """``(H, f, A, upper, lower, sense)`` for the daqp package, as ``benchmarks/mpc.py`` builds them."""
    return (np.ascontiguousarray(matrices.H), matrices.g.copy(), np.ascontiguousarray(matrices.A),
            np.minimum(matrices.uba, _BIG), np.maximum(matrices.lba, -_BIG),
            np.zeros(len(matrices.uba), dtype=c_int))


def walk(scene: str, iterations: int, solvers: dict | None = None):
    """A closed-loop walk; ``solvers`` maps a QP name to a replacement ``run`` (None: CasADi daqp)."""
    parameters = WalkingParameters()
    zeros = np.zeros(3)
    if scene == "field":
        field = paper_field()
        lookup = FieldLookup(field)
        generator = PatternGenerator(parameters, Pose2D(0.5, 2.5, -1.7), "daqp", "right",
                                     landmark=field.landmark, fov_half_angle=field.fov.half_angle)
    else:
        generator = PatternGenerator(parameters, Pose2D(0.0, 0.0, 0.0), "daqp", "left")
        reference = (ConstantReference(0.2, 0.0, 0.0, parameters) if scene == "straight"
                     else CurvedReference(parameters.horizon))
    for name, factory in (solvers or {}).items():
        qp = generator.position_qp if name == "position" else generator.orientation_qp
        qp.run = factory(qp)  # this generator's QP only (the softened variants stay on CasADi)
    saved = {"position": [], "orientation": []}
    com = []
    for _ in range(iterations):
        if scene == "field":
            reference = FieldReference(lookup.guidance(*generator.com_xy, 0.2), zeros, parameters.horizon)
        generator.advance(reference)
        saved["position"].append(generator.position_qp.parameters.copy())
        saved["orientation"].append(generator.orientation_qp.parameters.copy())
        com.append(np.array(generator.com_xy))
    steps = np.array([generator.known[step] for step in sorted(generator.known)])
    return generator, saved, steps, np.array(com)


def package_run(qp: qp_module.ParametricQP, warm: bool):
    """A ``run`` for ``qp`` solving its dense matrices with the daqp package (cold or warm-started)."""
    state = {}

    def run() -> bool:
        H, f, A, upper, lower, sense = dense(qp.matrices(qp.parameters))
        if not warm:
            x, _, exitflag, _ = daqp.solve(H, f, A, upper, lower, sense)
        elif "model" not in state:
            state["model"] = daqp.Model()
            state["model"].setup(H, f, A, upper, lower, sense)
            x, _, exitflag, _ = state["model"].solve()
        else:
            state["model"].update(H=H, f=f, A=A, bupper=upper, blower=lower)
            x, _, exitflag, _ = state["model"].solve()
        qp.found = exitflag > 0
        qp.status = qp_module.SUCCESS_STATUS if qp.found else f"daqp exitflag {exitflag}"
        qp._solution[0][:] = x if qp.found else 0.0
        return qp.found

    return run


def time_options(matrices: list[qp_module.QPMatrices], skip: int) -> dict[str, float]:
    """Median times (us) of the ways to call daqp on one QP sequence, after ``skip`` warm-up QPs."""
    data = [dense(m) for m in matrices]
    times = {key: [] for key in ("bare", "model_warm", "model_update", "model_warm_c_solve",
                                 "model_fb", "cold_c_setup", "cold_c_solve")}
    for H, f, A, upper, lower, sense in data:
        _, _, _, info = daqp.solve(H, f, A, upper, lower, sense)
        times["cold_c_setup"].append(info["setup_time"])
        times["cold_c_solve"].append(info["solve_time"])
    times["bare"] = [bare_daqp_seconds(m) for m in matrices]
    for key, full in (("model_warm", True), ("model_fb", False)):
        model = daqp.Model()
        model.setup(*data[0])
        for H, f, A, upper, lower, _ in data:
            started = time.perf_counter()
            if full:
                model.update(H=H, f=f, A=A, bupper=upper, blower=lower)
            else:
                model.update(f=f, bupper=upper, blower=lower)
            updated = time.perf_counter()
            _, _, _, info = model.solve()
            times[key].append(time.perf_counter() - started)
            if full:
                times["model_update"].append(updated - started)
                times["model_warm_c_solve"].append(info["solve_time"])
    return {key: float(np.median(values[skip:])) * 1e6 for key, values in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=300)
    parser.add_argument("--deviation", action="store_true",
                        help="also run the walks closed-loop on the daqp package and print the deviation")
    args = parser.parse_args()
    os.environ.setdefault("VISIWALK_COMPILE", "foreground")
    skip = 20
    for scene in ("straight", "field"):
        generator, saved, steps, com = walk(scene, args.iterations)
        rows = generator.log.rows[skip:]
        total = float(np.median([row[ROW_FIELDS.index("total_time")] for row in rows])) * 1e6
        print(f"== {scene}: iteration median {total:.1f} us ({args.iterations} iterations, first {skip} "
              f"discarded)")
        print(f"{'qp':<12} {'H,A const':>9} {'casadi':>7} {'bare':>6} {'model_warm':>10} {'(update':>8} "
              f"{'C solve)':>8} {'cold C setup':>12} {'C solve':>7} {'model_fb':>8}   [us]")
        for name in ("position", "orientation"):
            qp = generator.position_qp if name == "position" else generator.orientation_qp
            matrices = [qp.matrices(values) for values in saved[name]]
            constant = all(np.array_equal(m.H, matrices[0].H) and np.array_equal(m.A, matrices[0].A)
                           for m in matrices)
            casadi = float(np.median([row[ROW_FIELDS.index(f"{name}_solve")] for row in rows])) * 1e6
            t = time_options(matrices, skip)
            print(f"{name:<12} {str(constant):>9} {casadi:7.1f} {t['bare']:6.1f} {t['model_warm']:10.1f} "
                  f"{t['model_update']:8.1f} {t['model_warm_c_solve']:8.1f} {t['cold_c_setup']:12.1f} "
                  f"{t['cold_c_solve']:7.1f} {t['model_fb']:8.1f}")
        if args.deviation:
            for label, warm in (("daqp package, cold", False), ("daqp package, warm-started", True)):
                solvers = {name: (lambda qp, warm=warm: package_run(qp, warm))
                           for name in ("position", "orientation")}
                _, _, other_steps, other_com = walk(scene, args.iterations, solvers)
                count = min(len(steps), len(other_steps))
                print(f"  closed loop, {label}: max footstep deviation "
                      f"{np.max(np.abs(other_steps[:count, :2] - steps[:count, :2])):.2e} m, yaw "
                      f"{np.max(np.abs(other_steps[:count, 2] - steps[:count, 2])):.2e} rad, CoM "
                      f"{np.max(np.abs(other_com - com)):.2e} m, footsteps {len(other_steps)} vs "
                      f"{len(steps)}")


if __name__ == "__main__":
    main()
