"""Softened position re-solves of noisy walks: old (``"regions"`` stage always tried) vs the skip.

Runs the noisy paper experiments (2 and 3, ``seeds`` seeds each) on
``maps/examples/garcia2013.yaml`` twice in one process, interleaved: "old"
tries the ``"regions"`` stage at every hard failure, "new" skips it when the
hard rows alone are infeasible (:meth:`visiwalk.pg.generator.PatternGenerator._hard_rows_feasible`).
Prints per walk whether both gave the same footsteps and CoM (bit for bit),
the wall times, the softened solves per walk with their median time, and,
for the old walks, how far each "successful" ``"regions"`` solve violates its
own hard rows (CoP, capture, reachability).

    python benchmarks/softened_qp.py --seeds 5
"""

from __future__ import annotations

import argparse
import collections
import time

import numpy as np

from visiwalk import experiments
from visiwalk.maps.io import load_map
from visiwalk.pg import generator, qp


def main() -> None:
    """Run the A/B comparison and print it."""
    arguments = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arguments.add_argument("--seeds", type=int, default=5)
    seeds = arguments.parse_args().seeds
    skip = generator.PatternGenerator._hard_rows_feasible
    solves: dict[tuple, list[float]] = collections.defaultdict(list)
    violations: list[float] = []
    run = qp.ParametricQP.run
    mode = "old"

    def timed_run(self) -> bool:
        started = time.perf_counter()
        found = run(self)
        if self.softened or self.name == "position_hard_rows":
            solves[mode, self.name, self.size].append(time.perf_counter() - started)
        regions_stage = (self.name == "position" and self.softened
                         and self.size < self.rows + self.variable_count)
        if found and mode == "old" and regions_stage:
            data = self.matrices(self.parameters)
            rows = data.A @ self._solution[0]
            violations.append(float(np.max(np.maximum(rows - data.uba, data.lba - rows))))
        return found

    qp.ParametricQP.run = timed_run
    world = load_map("maps/examples/garcia2013.yaml")
    noisy = [experiment for experiment in experiments.experiments() if experiment.noisy]
    times: dict[str, list[float]] = collections.defaultdict(list)
    for experiment in noisy:
        for seed in range(seeds):
            walks = {}
            for mode in ("old", "new"):
                always = (lambda self, solved: True) if mode == "old" else skip
                generator.PatternGenerator._hard_rows_feasible = always
                started = time.perf_counter()
                walks[mode] = experiments.run_one(world, experiment, seed)
                times[mode].append(time.perf_counter() - started)
            old, new = walks["old"].result, walks["new"].result
            same = (len(old.footsteps) == len(new.footsteps) and np.array_equal(old.com, new.com)
                    and all(a == b for a, b in zip(old.footsteps, new.footsteps, strict=True)))
            print(f"{experiment.key} seed {seed}: identical {same}, "
                  f"steps {len(old.footsteps)}/{len(new.footsteps)}, "
                  f"outcome {walks['old'].outcome}/{walks['new'].outcome}, "
                  f"time {times['old'][-1]:.2f}/{times['new'][-1]:.2f} s")
    count = len(noisy) * seeds
    print(f"walks: old {sum(times['old']):.2f} s, new {sum(times['new']):.2f} s "
          f"(new/old {sum(times['new']) / sum(times['old']):.3f}); "
          f"median walk old {np.median(times['old']):.2f} s, new {np.median(times['new']):.2f} s")
    for (which, name, size), values in sorted(solves.items()):
        print(f"{which} {name} ({size} variables): {len(values) / count:.0f} per walk, "
              f"median {1e3 * np.median(values):.2f} ms, {sum(values) / count:.2f} s per walk")
    print(f"old 'regions' stage: {len(violations)} successes, max violation of their hard rows (m):",
          np.round(violations, 4).tolist())


if __name__ == "__main__":
    main()
