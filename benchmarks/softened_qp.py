"""Softened position re-solves of noisy walks: slack variables (old) vs daqp soft rows (new).

Runs the noisy paper experiments (2 and 3, ``seeds`` seeds each) on
``maps/examples/garcia2013.yaml`` twice in one process, interleaved per walk:
"old" re-solves a failed position QP with a free slack per softened row as
decision variables (:func:`visiwalk.pg.qp.compile_qp` ``soften_weight``,
solved by CasADi's daqp), "new" hands the same rows to daqp flagged soft with
the per-row weight ``1/w`` (:class:`visiwalk.pg.soft.DaqpSoftenedQP`, the
default). Prints per walk both outcomes, CPU times and footstep counts; then
per mode the CPU time of the walks, the softened solves per walk and their
median time; the ``"regions"`` stage's tries, successes and how far accepted
solutions violate their hard rows (CoP, capture, reachability); and, on the
every-row QPs the new walks solved, the error of both solvers against the
exact minimiser of the penalised problem (``docs/mpc.md``; largest error over
the decision vector, jerks in m/s³ and footsteps in m).

    python benchmarks/softened_qp.py --seeds 5
"""

from __future__ import annotations

import argparse
import collections
import functools
import time

import numpy as np

from visiwalk import experiments
from visiwalk.maps.io import load_map
from visiwalk.pg import formulation, qp, soft


def exact_minimiser(data: qp.QPMatrices, weight: float, start: np.ndarray) -> np.ndarray | None:
    """Minimiser of ``½uᵀHu + gᵀu + w/2 Σ dist(a_i u, [l_i, r_i])²`` (every row softened), or None.

    The violated set of ``start`` gives the linear system ``(H + w A_VᵀA_V) u =
    −g + w A_Vᵀ b_V`` of the optimality condition; it is re-solved (with one
    refinement step) until the violated set of its solution is the one it was
    built from.
    """
    u = start
    for _ in range(20):
        rows = data.A @ u
        above, below = rows > data.uba, rows < data.lba
        M = data.H + weight * (data.A[above].T @ data.A[above] + data.A[below].T @ data.A[below])
        rhs = -data.g + weight * (data.A[above].T @ data.uba[above] + data.A[below].T @ data.lba[below])
        new = np.linalg.solve(M, rhs)
        new += np.linalg.solve(M, rhs - M @ new)
        rows = data.A @ new
        if np.array_equal(rows > data.uba, above) and np.array_equal(rows < data.lba, below):
            return new
        u = new
    return None


def main() -> None:
    """Run the A/B comparison and print it."""
    arguments = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arguments.add_argument("--seeds", type=int, default=5)
    seeds = arguments.parse_args().seeds
    original = formulation.softened_position_qp
    solves: dict[tuple, list[float]] = collections.defaultdict(list)
    regions: dict[str, list] = collections.defaultdict(list)
    every_row: list[tuple] = []  # (walking parameters, QP parameters, new solution)
    mode = "old"

    def softened_position_qp(parameters, *args, native: bool = True, **keywords):
        made = original(parameters, *args, native=native, **keywords)
        made.walking_parameters = parameters  # for the checks below
        return made

    def watching(run):
        def timed(self) -> bool:
            started = time.process_time()
            found = run(self)
            elapsed = time.process_time() - started
            parameters = getattr(self, "walking_parameters", None)
            if parameters is None:  # not a softened position QP
                return found
            n = self.variable_count
            softened_rows = int(self.soft.sum()) if isinstance(self, soft.DaqpSoftenedQP) else self.size - n
            stage = "all" if softened_rows == self.rows else "regions"
            solves[mode, stage].append(elapsed)
            if stage == "regions":
                violation = np.nan
                if found:
                    data = self.matrices(self.parameters)
                    hard = np.ones(self.rows, dtype=bool)
                    hard[list(formulation.position_problem(parameters, True).qp.row_range("regions"))] = False
                    rows = data.A[:, :n] @ self.x[:n]
                    violation = soft.hard_row_violation(rows, data.lba, data.uba, hard)
                regions[mode].append((found, violation))
            elif mode == "new" and found:
                every_row.append((parameters, self.parameters.copy(), self.x.copy()))
            return found
        return timed

    qp.ParametricQP.run = watching(qp.ParametricQP.run)
    soft.DaqpSoftenedQP.run = watching(soft.DaqpSoftenedQP.run)
    world = load_map("maps/examples/garcia2013.yaml")
    noisy = [experiment for experiment in experiments.experiments() if experiment.noisy]
    experiments.run_one(world, noisy[0], seeds)  # warm caches (fields, compiled functions) first
    solves.clear(), regions.clear(), every_row.clear()
    times: dict[str, list[float]] = collections.defaultdict(list)
    for experiment in noisy:
        for seed in range(seeds):
            walks = {}
            for mode in ("old", "new"):
                native = mode == "new"
                formulation.softened_position_qp = functools.partial(softened_position_qp, native=native)
                started = time.process_time()
                walks[mode] = experiments.run_one(world, experiment, seed)
                times[mode].append(time.process_time() - started)
            old, new = walks["old"].result, walks["new"].result
            print(f"{experiment.key} seed {seed}: outcome {walks['old'].outcome}/{walks['new'].outcome}, "
                  f"steps {len(old.footsteps)}/{len(new.footsteps)}, "
                  f"CPU {times['old'][-1]:.2f}/{times['new'][-1]:.2f} s")
    formulation.softened_position_qp = original
    count = len(noisy) * seeds
    print(f"walks (CPU): old {sum(times['old']):.2f} s, new {sum(times['new']):.2f} s "
          f"(new/old {sum(times['new']) / sum(times['old']):.3f}); "
          f"median walk old {np.median(times['old']):.2f} s, new {np.median(times['new']):.2f} s")
    for (which, stage), values in sorted(solves.items()):
        print(f"{which} softened position solves, {stage} rows: {len(values) / count:.1f} per walk, "
              f"median {1e3 * np.median(values):.3f} ms, {sum(values) / count:.3f} s CPU per walk")
    for which in ("old", "new"):
        tries = regions[which]
        accepted = [violation for found, violation in tries if found]
        print(f"{which} 'regions' stage: {len(tries)} tries, {len(accepted)} solved, max violation of "
              f"their hard rows (m): {np.round(accepted, 4).tolist()}")
    references: dict = {}
    errors: dict[str, list[float]] = collections.defaultdict(list)
    for walking, parameters, x in every_row:
        if walking not in references:
            references[walking] = original(walking, "daqp", True, True, regions=True, native=False)
        reference = references[walking]
        data = reference.matrices(parameters)
        n = reference.variable_count
        unsoftened = qp.QPMatrices(data.H[:n, :n], data.g[:n], data.A[:, :n], data.lba, data.uba,
                                   data.lbx[:n], data.ubx[:n])
        exact = exact_minimiser(unsoftened, walking.softening_weight * walking.objective_scale, x)
        if exact is None:
            errors["unsettled"].append(1.0)
            continue
        reference.parameters[:] = parameters
        errors["new"].append(float(np.max(np.abs(x - exact))))
        if reference.run():
            errors["old"].append(float(np.max(np.abs(reference.x - exact))))
    for which in ("old", "new"):
        values = errors[which]
        print(f"{which} every-row solution vs exact minimiser ({len(values)} QPs): median "
              f"{np.median(values):.1e}, 90 % {np.quantile(values, 0.9):.1e}, max {np.max(values):.1e}")
    if errors["unsettled"]:
        print(f"exact minimiser not settled on {len(errors['unsettled'])} QPs")


if __name__ == "__main__":
    main()
