"""Root LP bounds of UTD on OPLib instances: the subtour LP against the arrival-time LP.

For each instance the ``scip`` engine's root fixing runs first
(:func:`cachetraj.solvers.root_fixing.root_fixing`, from the start heuristic's tour): its LP
bound over every arc, and the arcs a tour better than the start may use. On those arcs, in
HiGHS, the LP relaxation with

``subtour``
    every violated subtour cut (:func:`cachetraj.solvers.fractional.fractional_subtours`)
    separated until none is: the LP of the default model;
``arrival``
    plus the arrival-time cuts (:mod:`cachetraj.solvers.arrival_cuts`), one per round
    while no subtour cut is violated: the projection of ``build_utd_model(...,
    formulation="time")``'s LP onto the arcs, the same bound without its columns.

Prints each bound's gap to the best known value (``known_values.csv``), its seconds, rounds
and cuts; writes a CSV. A relaxation that reaches ``--time-limit`` seconds reports the
bound of its last LP, which is then not a bound (``converged`` false).

    python benchmarks/bench_root_bounds.py gr137-gen3-50 pr107-gen3-50 --time-limit 300
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import highspy
import numpy as np
import pandas as pd

import cachetraj as ct
from cachetraj.heuristics.construct import heuristic_start
from cachetraj.models.utd import model_arcs, round_trip_fits
from cachetraj.paths import reachable
from cachetraj.solvers.arrival_cuts import ArrivalWindows, violated_arrival_set
from cachetraj.solvers.conflicts import conflict_matrix
from cachetraj.solvers.fractional import fractional_subtours
from cachetraj.solvers.root_fixing import root_fixing

OPLIB = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "op"
RESULTS = Path(__file__).resolve().parent / "results"
INF = highspy.kHighsInf


class ArcLP:
    """The UTD LP over some arcs (visit columns ``0 .. n-1``, then the arcs), maximised."""

    def __init__(self, instance, tails, heads, visits, leave: bool):
        self.n, self.tails, self.heads = instance.n, tails, heads
        s, e, n = instance.start, instance.end, instance.n
        self.highs = h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.changeObjectiveSense(highspy.ObjSense.kMaximize)
        lower = np.zeros(n)
        lower[[s, e]] = 1.0
        upper = np.where(visits, 1.0, 0.0)
        upper[[s, e]] = 1.0
        h.addVars(n, lower, upper)
        h.changeColsCost(n, np.arange(n, dtype=np.int32), instance.scores.astype(float))
        h.addVars(len(tails), np.zeros(len(tails)), np.ones(len(tails)))
        for i in range(n):
            out = n + np.flatnonzero(tails == i)
            into = n + np.flatnonzero(heads == i)
            if i == s:
                self.row(1.0 if leave or not instance.closed else 0.0, 1.0, out, 1.0)
                if instance.closed:
                    self.row(
                        0.0, 0.0, np.r_[into, out], np.r_[np.ones(len(into)), -np.ones(len(out))]
                    )
            elif i == e:
                self.row(1.0, 1.0, into, 1.0)
            else:
                for arcs in (out, into):
                    self.row(0.0, 0.0, np.r_[arcs, i], np.r_[np.ones(len(arcs)), -1.0])
        times = instance.times[tails, heads] / instance.budget  # in budgets: HiGHS's scale
        self.row(-INF, 1.0 + 1e-9, n + np.arange(len(tails)), times)

    def row(self, lower, upper, columns, values) -> None:
        columns = np.asarray(columns, dtype=np.int32)
        values = np.broadcast_to(np.asarray(values, dtype=float), columns.shape)
        self.highs.addRow(lower, upper, len(columns), columns, np.ascontiguousarray(values))

    def subtour_cut(self, members, k) -> None:
        inside = np.zeros(self.n, dtype=bool)
        inside[list(members)] = True
        leaving = self.n + np.flatnonzero(inside[self.tails] & ~inside[self.heads])
        self.row(0.0, INF, np.r_[leaving, k], np.r_[np.ones(len(leaving)), -1.0])

    def solve(self) -> tuple[float, np.ndarray, np.ndarray]:
        self.highs.run()
        values = np.asarray(self.highs.getSolution().col_value)
        return self.highs.getInfo().objective_function_value, values[: self.n], values[self.n :]


def relaxation(instance, tails, heads, visits, leave, cuts, arrival: bool, seconds: float):
    began = time.perf_counter()
    lp = ArcLP(instance, tails, heads, visits, leave)
    for members, k in cuts:
        lp.subtour_cut(members, k)
    windows = ArrivalWindows.of(instance, tails, heads) if arrival else None
    rounds = subtour = arrivals = 0
    converged = False
    while time.perf_counter() - began < seconds:
        value, y, x = lp.solve()
        found = fractional_subtours(
            tails, heads, x, y, instance.start, instance.end, tolerance=1e-4
        )
        for members, k in found:
            lp.subtour_cut(members, k)
        subtour += len(found)
        inside = None
        if windows is not None and not found:
            inside = violated_arrival_set(windows, x, 1e-4 * instance.budget)
            if inside is not None:
                coefs = windows.coefficients(inside) / instance.budget
                nonzero = np.flatnonzero(np.abs(coefs) > 1e-12)
                lp.row(-INF, 0.0, lp.n + nonzero, coefs[nonzero])
                arrivals += 1
        if not found and inside is None:
            converged = True
            break
        rounds += 1
    return {
        "bound": value,
        "seconds": time.perf_counter() - began,
        "rounds": rounds,
        "subtour_cuts": subtour,
        "arrival_cuts": arrivals,
        "converged": converged,
    }


def run(name: str, seconds: float) -> list[dict]:
    generation = name.split("-")[1]
    path = OPLIB / "oplib" / "instances" / generation / f"{name}.oplib"
    known = pd.read_csv(OPLIB / "known_values.csv")
    best = float(known.loc[known.instance.str.endswith(f"/{name}.oplib"), "best_known"].iloc[0])
    instance = ct.read_instance(path)
    tour = heuristic_start(instance, seed=0, seconds=3.0)
    arcs, visits = model_arcs(instance), reachable(instance)
    leave = round_trip_fits(instance, arcs, visits)
    conflicts = conflict_matrix(instance, visits)
    began = time.perf_counter()
    fixing = root_fixing(
        instance,
        arcs,
        visits,
        tour,
        conflicts=conflicts if conflicts.any() else None,
        leave_start=leave,
        deadline=began + seconds,
    )
    kept = list(itertools.compress(arcs, fixing.keep_arcs))
    tails, heads = (np.array(side, dtype=np.int64) for side in zip(*kept, strict=True))
    rows = [
        {
            "instance": name,
            "best_known": best,
            "start": instance.tour_score(tour),
            "relaxation": "root-fixing",
            "arcs": len(arcs),
            "bound": fixing.bound,
            "seconds": time.perf_counter() - began,
            "converged": bool(fixing.stats.get("converged")),
        }
    ]
    for arrival in (False, True):
        outcome = relaxation(
            instance,
            tails,
            heads,
            visits & fixing.keep_visits,
            leave,
            fixing.cuts,
            arrival,
            seconds,
        )
        rows.append(
            {
                "instance": name,
                "best_known": best,
                "start": instance.tour_score(tour),
                "relaxation": "arrival" if arrival else "subtour",
                "arcs": len(kept),
                **outcome,
            }
        )
    for row in rows:
        row["gap_pct"] = 100.0 * (row["bound"] - best) / best
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("instances", nargs="+", help="OPLib names, e.g. gr137-gen3-50")
    parser.add_argument("--time-limit", type=float, default=300.0, help="seconds per LP")
    parser.add_argument("--csv", default="root_bounds.csv", help="file under results/")
    args = parser.parse_args(argv)
    rows = []
    for name in args.instances:
        rows += run(name, args.time_limit)
        frame = pd.DataFrame(rows)
        frame.to_csv(RESULTS / args.csv, index=False)
        print(frame[frame.instance == name].round(2).to_string(index=False), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
