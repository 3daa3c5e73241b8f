"""Root LP bounds of the joint caching model by relaxation: how much a per-file tour adds.

On points of ``bench_caching.py``'s grid, the LP relaxation, every violated subtour cut
separated (:func:`cachetraj.solvers.fractional.fractional_subtours`) until none is, of

``pairs``
    the pair form (:func:`cachetraj.caching.build_caching_model`, ``rewards="pairs"``):
    what the default location form reaches with every reward cut, SCIP's root before its
    own cuts and branching;
``file-rows``
    plus ``sum_i w_if served[i, f] <= U_f cached[f]`` for each file, ``U_f`` the UTD LP
    bound with the file's rewards ``w_if`` as scores
    (:func:`cachetraj.solvers.root_fixing.root_fixing`): a file earns at most what one
    tour collects of it;
``file-tours``
    plus, for each file, an arc flow ``x^f`` of its own whose visits ``v^f_i`` cover
    ``served[i, f]``, leaving the start ``cached[f]`` times, within ``cached[f]`` times the
    budget, with its own subtour cuts (the extended formulation: the share of each cached
    file must itself be a fractional tour; at integer points ``x^f = cached[f] x``). Valid,
    and F times the arcs in columns: a measurement of the relaxation, not an engine.

next to the best pair ``joint`` finds in ``--heuristic-time`` seconds. Prints each bound's
gap to that pair, its seconds and LP columns; writes a CSV.

    python benchmarks/bench_caching_bounds.py --n 50 --files 20 --capacity 0.5 --seeds 2
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import highspy
import numpy as np
import pandas as pd
from bench_caching import grid_problem, point_row

from cachetraj.caching import build_caching_model, solve_caching
from cachetraj.heuristics.ils import warm_up
from cachetraj.models.utd import MODEL_SLACK
from cachetraj.solvers.arrival_cuts import ArrivalWindows, violated_arrival_set
from cachetraj.solvers.fractional import fractional_subtours
from cachetraj.solvers.root_fixing import ARRIVAL_TOL, root_fixing

RELAXATIONS = ("pairs", "pairs-arrival", "file-rows", "file-rows-arrival", "file-tours")
INF = highspy.kHighsInf


class JointLP:
    """The pair form's LP in HiGHS (maximised), with the rows of a relaxation and a
    subtour-cut loop over the tour's flow and, for ``file-tours``, every file's flow; with
    ``-arrival``, the tour's arrival cuts; with ``leave_start``, the start left once."""

    def __init__(self, model, relaxation: str, leave_start: bool = False):
        instance, catalogue = model.instance, model.catalogue
        relaxation, arrival, _ = relaxation.partition("-arrival")
        self.s, self.e, self.n = instance.start, instance.end, instance.n
        arcs = list(model.A)
        self.tails = np.array([i for i, _ in arcs], dtype=np.int64)
        self.heads = np.array([j for _, j in arcs], dtype=np.int64)
        self.scale = scale = max(1.0, float(instance.budget))
        self.times = np.array([model.d[a] for a in arcs]) / scale
        self.budget = (float(instance.budget) + MODEL_SLACK) / scale
        self.highs = highspy.Highs()
        self.highs.setOptionValue("output_flag", False)
        self.highs.changeObjectiveSense(highspy.ObjSense.kMaximize)
        n, files = self.n, catalogue.n_files
        visit_ub = np.array(
            [0.0 if model.y[i].fixed and model.y[i].value == 0 else 1.0 for i in range(n)]
        )
        visit_lb = np.zeros(n)
        visit_lb[[self.s, self.e]] = visit_ub[[self.s, self.e]] = 1.0
        self.y = self._columns(np.zeros(n), visit_lb, visit_ub)
        self.x = self._columns(np.zeros(len(arcs)), 0.0, 1.0)
        self.c = self._columns(np.zeros(files), 0.0, 1.0)
        pairs = list(model.SERVED)
        self.pairs = pairs
        weights = np.array([catalogue.weights[i, f] for i, f in pairs], dtype=float)
        self.z = self._columns(weights, 0.0, 1.0)
        self._flow(self.x, self.y)
        self._row(-INF, self.budget, self.x, self.times)
        if leave_start:
            leaving = self.x[self.tails == self.s]
            self._row(1.0, INF, leaving, np.ones(len(leaving)))
        self.windows = ArrivalWindows.of(instance, self.tails, self.heads) if arrival else None
        sizes = catalogue.sizes.astype(float)
        self._row(-INF, float(catalogue.capacity), self.c, sizes)
        ends = {self.s, self.e}
        by_location: dict[int, list[int]] = {}
        for p, (i, f) in enumerate(pairs):
            self._row(-INF, 0.0, [self.z[p], self.c[f]], [1.0, -1.0])
            if i not in ends:
                self._row(-INF, 0.0, [self.z[p], self.y[i]], [1.0, -1.0])
                by_location.setdefault(i, []).append(p)
        for i, served in by_location.items():
            load = [sizes[pairs[p][1]] for p in served]
            self._row(-INF, 0.0, [*self.z[served], self.y[i]], [*load, -catalogue.capacity])
        self.flows: list[tuple[np.ndarray, np.ndarray]] = [(self.x, self.y)]
        if relaxation == "file-rows":
            self._file_rows(model, arcs, visit_ub > 0)
        elif relaxation == "file-tours":
            self._file_tours(visit_ub)

    def _columns(self, cost, lower, upper) -> np.ndarray:
        count = len(cost)
        first = self.highs.getNumCol()
        lower = np.broadcast_to(np.asarray(lower, dtype=float), count)
        upper = np.broadcast_to(np.asarray(upper, dtype=float), count)
        self.highs.addVars(count, np.ascontiguousarray(lower), np.ascontiguousarray(upper))
        columns = np.arange(first, first + count, dtype=np.int32)
        self.highs.changeColsCost(count, columns, np.asarray(cost, dtype=float))
        return columns

    def _row(self, lower, upper, columns, values) -> None:
        columns = np.asarray(columns, dtype=np.int32)
        self.highs.addRow(lower, upper, len(columns), columns, np.asarray(values, dtype=float))

    def _flow(self, x: np.ndarray, visit: np.ndarray) -> None:
        """Out- and in-flow of each location equal to its visit column; the start's out-flow
        at most ``visit[start]`` (a closed tour: its in-flow equal to its out-flow)."""
        s, e = self.s, self.e
        for i in range(self.n):
            out = x[self.tails == i]
            into = x[self.heads == i]
            if s == e and i == s:
                self._row(-INF, 0.0, [*out, visit[i]], [1.0] * len(out) + [-1.0])
                self._row(0.0, 0.0, [*into, *out], [1.0] * len(into) + [-1.0] * len(out))
                continue
            # a path: nothing into the start, nothing out of the end
            out_visit = [] if i == e else [visit[i]]
            in_visit = [] if i == s else [visit[i]]
            self._row(0.0, 0.0, [*out, *out_visit], [1.0] * len(out) + [-1.0] * len(out_visit))
            self._row(0.0, 0.0, [*into, *in_visit], [1.0] * len(into) + [-1.0] * len(in_visit))

    def _file_rows(self, model, arcs, reachable) -> None:
        catalogue, instance = model.catalogue, model.instance
        weights = np.asarray(
            catalogue.weights.toarray() if catalogue.is_sparse else catalogue.weights
        )
        for f in range(catalogue.n_files):
            fixing = root_fixing(
                instance.with_scores(weights[:, f]), arcs, reachable, [self.s, self.e]
            )
            mine = [p for p, (_, g) in enumerate(self.pairs) if g == f]
            values = [weights[self.pairs[p][0], f] for p in mine]
            self._row(-INF, 0.0, [*self.z[mine], self.c[f]], [*values, -fixing.certified_bound])

    def _file_tours(self, visit_ub: np.ndarray) -> None:
        for f in range(len(self.c)):
            x = self._columns(np.zeros(len(self.tails)), 0.0, 1.0)
            v = self._columns(np.zeros(self.n), 0.0, visit_ub)
            for end in {self.s, self.e}:  # the file's start (and end) visit is cached[f]
                self._row(0.0, 0.0, [v[end], self.c[f]], [1.0, -1.0])
            for p, (i, g) in enumerate(self.pairs):
                if g == f and i not in (self.s, self.e):
                    self._row(-INF, 0.0, [self.z[p], v[i]], [1.0, -1.0])
            self._flow(x, v)
            self._row(-INF, 0.0, [*x, self.c[f]], [*self.times, -self.budget])
            self.flows.append((x, v))

    def solve(self) -> tuple[float, int]:
        """The LP's optimum once no subtour cut (and with ``-arrival`` no arrival cut) is
        violated, and the rounds it took."""
        rounds = 0
        while True:
            self.highs.run()
            rounds += 1
            values = np.asarray(self.highs.getSolution().col_value)
            found = 0
            for x, v in self.flows:
                for members, k in fractional_subtours(
                    self.tails, self.heads, values[x], values[v], self.s, self.e
                ):
                    inside = np.zeros(self.n, dtype=bool)
                    inside[list(members)] = True
                    leaving = x[inside[self.tails] & ~inside[self.heads]]
                    self._row(0.0, INF, [*leaving, v[k]], [1.0] * len(leaving) + [-1.0])
                    found += 1
            if not found and self.windows is not None:
                tolerance = ARRIVAL_TOL * self.scale
                inside = violated_arrival_set(self.windows, values[self.x], tolerance)
                if inside is not None:
                    self._row(-INF, 0.0, self.x, self.windows.coefficients(inside) / self.scale)
                    found = 1
            if not found:
                return self.highs.getInfo().objective_function_value, rounds


def run_point(
    n, files, capacity, fit, locality, seed, relaxations, heuristic_time, leave_start
) -> dict:
    instance, catalogue, _ = grid_problem(n, files, capacity, fit, locality, seed)
    best = solve_caching(
        instance, catalogue, method="joint", time_limit=heuristic_time, seed=seed
    ).score
    row = point_row(n, files, capacity, fit, locality, seed)
    row |= {"leave_start": leave_start, "joint": round(best, 4)}
    model = build_caching_model(instance, catalogue, rewards="pairs")
    for relaxation in relaxations:
        began = time.perf_counter()
        lp = JointLP(model, relaxation, leave_start)
        bound, rounds = lp.solve()
        row[f"{relaxation}_bound"] = round(bound, 4)
        row[f"{relaxation}_gap_pct"] = round(100 * (bound - best) / best, 2) if best else 0.0
        row[f"{relaxation}_s"] = round(time.perf_counter() - began, 1)
        row[f"{relaxation}_rounds"] = rounds
        row[f"{relaxation}_columns"] = lp.highs.getNumCol()
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, nargs="+", default=[50])
    parser.add_argument("--files", type=int, nargs="+", default=[20])
    parser.add_argument("--capacity", type=float, nargs="+", default=[0.2, 0.5])
    parser.add_argument("--fit", type=float, nargs="+", default=[1 / 3])
    parser.add_argument("--locality", type=float, nargs="+", default=[1.0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--relaxations", nargs="+", choices=RELAXATIONS, default=RELAXATIONS)
    parser.add_argument("--heuristic-time", type=float, default=1.0, help="seconds of joint")
    parser.add_argument(
        "--leave-start", action="store_true", help="the tour leaves its start (engine's row)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path(__file__).parent / "results" / "bench_caching_bounds.csv",
    )
    args = parser.parse_args(argv)
    warm_up()
    rows = []
    grid = itertools.product(args.n, args.files, args.capacity, args.fit, args.locality, args.seeds)
    for point in grid:
        rows.append(run_point(*point, args.relaxations, args.heuristic_time, args.leave_start))
        args.out.parent.mkdir(parents=True, exist_ok=True)
        pd.DataFrame(rows).to_csv(args.out, index=False)  # after every point: a long run keeps them
        line = ", ".join(f"{key} {value}" for key, value in rows[-1].items())
        print(f"point {len(rows)}: {line}", flush=True)
    table = pd.DataFrame(rows)
    shown = ["n", "files", "capacity", "fit", "locality", "seed", "leave_start", "joint"]
    shown += [f"{r}_{k}" for r in args.relaxations for k in ("bound", "gap_pct", "s")]
    print()
    print(table[shown].to_string(index=False))
    print()
    for relaxation in args.relaxations:
        gaps = table[f"{relaxation}_gap_pct"]
        print(
            f"{relaxation:>10}: gap to joint's pair mean {gaps.mean():.2f} %, "
            f"max {gaps.max():.2f} %; seconds mean {table[f'{relaxation}_s'].mean():.1f}"
        )
    print(f"CSV: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
