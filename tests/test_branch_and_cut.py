"""SCIP branch-and-cut: exact on tiny instances, generic over model extensions, honest limits.

The published optima (Tsiligirides, Chao, small OPLib) run for this engine through
``tests/test_known_optima.py``, which is parametrised over every exact engine; here only
what that file does not cover.
"""

from __future__ import annotations

import csv

import numpy as np
import pyomo.environ as pyo
import pytest
from conftest import OP_DIR, assert_matches_brute_force, tiny_instances
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import Instance, check, check_result, paper_instance
from cachetraj.heuristics.construct import heuristic_start, visit_all_tour
from cachetraj.heuristics.greedy import greedy_tour
from cachetraj.io import read_instance
from cachetraj.models import build_utd_model
from cachetraj.models.utd import round_trip_fits
from cachetraj.paths import reachable
from cachetraj.solvers.branch_and_cut import solve_model, solve_scip
from cachetraj.solvers.enumerate import solve_brute_force
from cachetraj.solvers.exact import ENGINES, solve_exact
from cachetraj.solvers.fractional import fractional_subtours
from cachetraj.solvers.root_fixing import _RootLP, root_fixing
from cachetraj.solvers.translate import translate

#: the default engine, and SCIP searching on its own (no shortcut, no start, no restart;
#: 2-cycle rows; max-flow separation at every depth)
CONFIGS = {
    "default": {},
    "search": {
        "trivial": False,
        "incumbent": False,
        "strengthen": True,
        "flow_depth": None,
        "restart": False,
    },
    "integer-cuts-only": {"trivial": False, "incumbent": False, "fractional": False},
    # fractional cuts at the root only, and a start tour from a fixed heuristic time
    "root-cuts-timed-start": {"trivial": False, "separation_depth": 0, "start_time": 0.02},
    # arcs and visits dropped by the reduced costs of the priced root LP
    "root-fixing": {"trivial": False, "root_fixing": True},
    # no conflict cliques (root LP and SCIP)
    "no-conflicts": {"trivial": False, "conflicts": False},
    # the closed tour may stay home in the root LP and the model
    "may-stay-home": {"trivial": False, "leave_start": False},
    # arrival-time cuts in the root LP, its binding ones given to SCIP
    "arrival-cuts": {"trivial": False, "arrival_cuts": True},
}


def agrees_with_brute_force(instance: Instance, options: dict) -> None:
    assert_matches_brute_force(instance, solve_scip(instance, **options))


@pytest.mark.parametrize("config", CONFIGS)
@settings(max_examples=150, deadline=None)
@given(instance=tiny_instances(closed=True, max_n=10))
def test_closed_tours_match_brute_force(instance, config):
    agrees_with_brute_force(instance, CONFIGS[config])


@pytest.mark.parametrize("config", CONFIGS)
@settings(max_examples=150, deadline=None)
@given(instance=tiny_instances(closed=False, max_n=10))
def test_paths_match_brute_force(instance, config):
    agrees_with_brute_force(instance, CONFIGS[config])


def test_named_fixtures(tiny_closed, tiny_path, empty_budget, all_fit):
    for instance, optimum in ((tiny_closed, 14), (tiny_path, 12), (empty_budget, 0), (all_fit, 24)):
        for options in CONFIGS.values():
            result = solve_scip(instance, **options)
            check_result(instance, result)
            assert result.status == "optimal"
            assert result.score == pytest.approx(optimum)


def test_unreachable_end_is_infeasible():
    instance = Instance.from_coordinates([(0, 0), (5, 0), (1, 0)], [0, 1, 1], budget=3, end=1)
    assert solve_scip(instance).status == "infeasible"
    assert solve_scip(instance, trivial=False, incumbent=False).status == "infeasible"


def test_registered_as_exact_engine(tiny_closed):
    assert "scip" in ENGINES
    result = solve_exact(tiny_closed, engine="scip")
    check_result(tiny_closed, result)
    assert result.method == "exact/scip"
    assert result.score == pytest.approx(14)


def test_time_limit_returns_checked_tour_and_bound():
    instance = paper_instance(80, 8.0, seed=0)
    result = solve_scip(instance, time_limit=2.0)
    check_result(instance, result)
    assert result.status == "time_limit"
    assert result.bound >= result.score
    assert result.gap is not None and result.gap > 0
    # on a loaded machine the limit may come at the root, or before SCIP (the start tour)
    stats = result.stats
    assert stats.get("nodes", 0) >= 0 and ("nodes" in stats or "incumbent_score" in stats)


def test_stats_report_the_search():
    instance = paper_instance(30, 5.0, seed=3)
    result = solve_scip(instance, trivial=False)
    check_result(instance, result)
    assert result.status == "optimal"
    stats = result.stats
    assert stats["nodes"] >= 1 and stats["separation_calls"] >= 1
    assert stats["cuts_fractional"] + stats["cuts_integer"] >= 1
    assert stats["root_bound"] is None or stats["root_bound"] >= result.score - 1e-6
    assert stats["incumbent_score"] <= result.score + 1e-9
    assert stats["leave_start"]  # a closed tour with round trips in its budget
    stays = solve_scip(instance, trivial=False, leave_start=False)
    assert not stays.stats["leave_start"] and stays.score == pytest.approx(result.score)


def test_trivial_case_visits_everything():
    instance = paper_instance(40, 16.0, seed=1)  # a budget that fits every location
    tour = visit_all_tour(instance)
    assert tour is not None and sorted(tour[1:-1]) == sorted(np.flatnonzero(instance.scores > 0))
    result = solve_scip(instance)
    check_result(instance, result)
    assert result.status == "optimal" and result.stats["trivial"]
    assert result.score == pytest.approx(instance.scores.sum())
    searched = solve_scip(instance, trivial=False)
    assert searched.score == pytest.approx(result.score)


def test_extended_model_is_respected(tiny_closed):
    """A model that adds a variable, constraints and its own objective is solved as it is."""
    model = build_utd_model(tiny_closed)
    # forbid visiting 2 and 3 together, and pay a bonus of 6 for a visit to 4 if 1 is skipped
    model.apart = pyo.Constraint(expr=model.y[2] + model.y[3] <= 1)
    model.bonus = pyo.Var(domain=pyo.Binary)
    model.bonus_needs_4 = pyo.Constraint(expr=model.bonus <= model.y[4])
    model.bonus_needs_no_1 = pyo.Constraint(expr=model.bonus <= 1 - model.y[1])
    model.objective.deactivate()
    model.reward = pyo.Objective(
        expr=sum(model.score[i] * model.y[i] for i in model.N) + 6 * model.bonus,
        sense=pyo.maximize,
    )
    outcome = solve_model(model)
    assert outcome.status == "optimal"
    tour = outcome.tour
    visited = set(tour)
    assert not {2, 3} <= visited
    # enumerate every set of locations the extension allows, on the same instance
    best = 0.0
    for subset in range(1 << 5):
        chosen = {k + 1 for k in range(5) if subset >> k & 1}
        if {2, 3} <= chosen or not fits(tiny_closed, chosen):
            continue
        bonus = 6 if 4 in chosen and 1 not in chosen else 0
        best = max(best, sum(tiny_closed.scores[k] for k in chosen) + bonus)
    assert outcome.objective == pytest.approx(best)
    check(tiny_closed, tiny_closed.ids_of(tour))
    assert pyo.value(model.bonus) == (1 if 4 in visited and 1 not in visited else 0)


def fits(instance: Instance, chosen: set[int]) -> bool:
    """Whether a closed tour through exactly ``chosen`` fits the budget (by brute force)."""
    keep = [instance.start, *sorted(chosen)]
    sub = Instance.from_matrix(
        instance.times[np.ix_(keep, keep)], [0.0] + [1.0] * len(chosen), budget=instance.budget
    )
    return solve_brute_force(sub).score >= len(chosen) - 1e-9


def test_translation_keeps_fixed_variables_as_constants(tiny_closed):
    model = build_utd_model(tiny_closed)
    translation = translate(model)
    free = [v for v in model.component_data_objects(pyo.Var) if not v.fixed]
    assert len(translation.variables) <= len(free)
    assert all(not var.fixed for var in translation.variables)
    assert translation.objective_constant == pytest.approx(tiny_closed.fixed_score)


def test_fractional_separation_finds_the_violated_set():
    # closed tour at 0; the LP point sends 0.5 around 0-1-0 and a full cycle 2-3-4-2
    arcs = [(0, 1), (1, 0), (2, 3), (3, 4), (4, 2), (1, 2), (2, 1)]
    values = np.array([0.5, 0.5, 0.9, 0.9, 0.9, 0.1, 0.1])
    tails = np.array([i for i, _ in arcs])
    heads = np.array([j for _, j in arcs])
    visits = np.array([1.0, 0.6, 1.0, 0.9, 0.9])
    found = fractional_subtours(tails, heads, values, visits, 0, 0, tolerance=1e-3)
    sets = {frozenset(s): k for s, k in found}
    assert frozenset({2, 3, 4}) in sets
    assert sets[frozenset({2, 3, 4})] == 2
    for subset, k in found:
        inside = np.isin(tails, list(subset)) & ~np.isin(heads, list(subset))
        assert values[inside].sum() < visits[k] - 1e-3


def test_incumbent_does_not_cut_off_a_detour_optimum():
    # Found by hypothesis: the optimum 1-6-2-5-4 passes through 5 (score 0) because 2-5-4 is
    # shorter than 2-4; with the start tour 1-2-4 as incumbent SCIP's strong dual reductions
    # kept only a subtour solution of score 2, and the bound fell to 1.
    times = np.array(
        [
            [0, 12, 1, 1, 13, 1, 3],
            [12, 0, 12, 13, 1, 12, 12],
            [1, 12, 0, 2, 13, 1, 3],
            [1, 13, 2, 0, 13, 1, 2],
            [13, 1, 13, 13, 0, 11, 13],
            [1, 12, 1, 1, 11, 0, 3],
            [3, 12, 3, 2, 13, 3, 0],
        ],
        dtype=float,
    )
    instance = Instance.from_matrix(times, [0, 0, 1, 0, 0, 0, 1], budget=27, start=1, end=4)
    for options in CONFIGS.values():
        result = solve_scip(instance, **options)
        assert_matches_brute_force(instance, result)
        assert result.score == pytest.approx(2)


@st.composite
def circulations(draw):
    # an LP-like point: weighted cycles (through the depot 0 or not), visits = inflow
    n = draw(st.integers(3, 8))
    flow: dict[tuple[int, int], float] = {}
    for _ in range(draw(st.integers(1, 5))):
        cycle = draw(st.permutations(range(n)))[: draw(st.integers(2, n))]
        weight = draw(st.floats(0.05, 1.0))
        for i, j in zip(cycle, cycle[1:] + cycle[:1], strict=True):
            flow[i, j] = flow.get((i, j), 0.0) + weight
    arcs = sorted(flow)
    tails = np.array([i for i, _ in arcs])
    heads = np.array([j for _, j in arcs])
    values = np.array([flow[a] for a in arcs])
    visits = np.bincount(heads, weights=values, minlength=n)
    return tails, heads, values, visits


@settings(max_examples=300, deadline=None)
@given(circulations())
def test_fractional_separation_finds_a_violated_set_whenever_one_exists(point):
    # judged against every vertex set avoiding the depot
    tails, heads, values, visits = point
    n, tolerance = len(visits), 1e-3

    def violation(subset):
        inside = np.zeros(n, dtype=bool)
        inside[list(subset)] = True
        leaving = values[inside[tails] & ~inside[heads]].sum()
        return max(visits[k] for k in subset) - leaving

    found = fractional_subtours(tails, heads, values, visits, 0, 0, tolerance=tolerance)
    for subset, k in found:
        assert 0 not in subset and k in subset
        assert visits[k] == max(visits[i] for i in subset)
        assert violation(subset) > tolerance
    others = range(1, n)
    subsets = [
        [i for b, i in enumerate(others) if mask >> b & 1] for mask in range(1, 2 ** (n - 1))
    ]
    worst = max(violation(subset) for subset in subsets)
    if worst > tolerance + 1e-9:
        assert found
    else:
        assert not found


def test_fractional_separation_by_min_cut_only():
    # 0 <-> 1 carries 0.75 each way, 1 <-> 2 0.2: every component holds the depot or is cut
    # by y, but {1, 2} is fed by 0.75 while y_1 = 0.95
    arcs = [(0, 1), (1, 0), (1, 2), (2, 1)]
    values = np.array([0.75, 0.75, 0.2, 0.2])
    tails = np.array([i for i, _ in arcs])
    heads = np.array([j for _, j in arcs])
    visits = np.array([1.0, 0.95, 0.2])
    assert fractional_subtours(tails, heads, values, visits, 0, 0, max_flow=False) == []
    found = fractional_subtours(tails, heads, values, visits, 0, 0, tolerance=1e-3)
    assert found == [({1, 2}, 1)]


def test_no_cut_for_a_tour():
    arcs = [(0, 1), (1, 2), (2, 0)]
    tails = np.array([i for i, _ in arcs])
    heads = np.array([j for _, j in arcs])
    visits = np.array([1.0, 1.0, 1.0, 0.0])
    assert fractional_subtours(tails, heads, np.ones(3), visits, 0, 0) == []


KNOWN = OP_DIR / "known_values.csv"


def known_row(instance: str) -> dict:
    with open(KNOWN, newline="") as handle:
        return next(row for row in csv.DictReader(handle) if row["instance"] == instance)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["oplib/instances/gen3/kroA150-gen3-50.oplib"])
def test_oplib_beyond_known_optima_file(name):
    if not KNOWN.is_file():
        pytest.skip(f"benchmark data not found at {OP_DIR}")
    row = known_row(name)
    instance = read_instance(OP_DIR / name)
    best = float(row["best_known"])
    result = solve_scip(instance, time_limit=300)
    check_result(instance, result)
    assert result.status in ("optimal", "time_limit")
    assert result.score <= best + 1e-6 <= result.bound + 2e-6
    if result.status == "optimal":
        assert result.score == pytest.approx(best)


def root_lp(instance: Instance, cuts: list, leave: bool = False) -> tuple[_RootLP, np.ndarray]:
    model = build_utd_model(instance)
    arcs = list(model.A)
    tails, heads = np.array([i for i, _ in arcs]), np.array([j for _, j in arcs])
    lp = _RootLP(instance, tails, heads, reachable(instance), leave)
    lp.add_arcs(np.arange(len(arcs) // 2))
    lp.add_cuts(cuts)
    lp.add_arcs(np.arange(len(arcs)))  # the later arcs join the cuts' rows as columns
    assert lp.solve(np.inf)
    return lp, tails


@pytest.mark.parametrize(("closed", "leave"), [(True, False), (True, True), (False, False)])
def test_root_lp_reduced_costs_are_highs_duals(closed, leave):
    instance = paper_instance(12, 3.0, seed=1)
    if not closed:
        instance = Instance.from_matrix(instance.times, instance.scores, budget=3.0, end=5)
    lp, _ = root_lp(instance, [({1, 2, 3}, 2), ({4, 6}, 6)], leave)
    arc_costs, visit_costs = lp.reduced_costs()
    duals = np.asarray(lp.highs.getSolution().col_dual)
    assert arc_costs == pytest.approx(duals[lp.in_lp], abs=1e-7)
    assert visit_costs == pytest.approx(duals[: instance.n], abs=1e-7)


@settings(max_examples=60, deadline=None)
@given(instance=tiny_instances(max_n=9), leave=st.booleans())
def test_root_fixing_keeps_every_better_tour(instance, leave):
    # the optimum either is the start tour's value or uses only arcs and visits kept; with
    # the tour leaving its start too, where the engine asks for it (a round trip fits)
    best = solve_brute_force(instance)
    start_tour = heuristic_start(instance, time_limit=0.05)
    if best.status == "infeasible" or start_tour is None:
        return
    model = build_utd_model(instance)
    arcs = list(model.A)
    leave = leave and round_trip_fits(instance, arcs, reachable(instance))
    fixing = root_fixing(instance, arcs, reachable(instance), start_tour, leave_start=leave)
    tour = [instance.index(location) for location in best.tour]
    if best.score > instance.tour_score(start_tour) + 1e-9:
        kept = {arc for arc, keep in zip(arcs, fixing.keep_arcs, strict=True) if keep}
        assert set(zip(tour, tour[1:], strict=False)) <= kept
        assert fixing.keep_visits[tour].all()
    assert fixing.bound is None or fixing.bound >= best.score - 1e-6


def fixing_from_start(instance: Instance, **options):
    """:func:`root_fixing` over every arc of ``instance`` from the greedy tour (``None``
    without one): the same start on every call, as the time-limited heuristic's is not."""
    start_tour = greedy_tour(instance)
    if start_tour is None:
        return None
    arcs = list(build_utd_model(instance).A)
    return root_fixing(instance, arcs, reachable(instance), start_tour, **options)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(10, 25), budget=st.floats(2.0, 6.0))
def test_root_fixing_binding_cuts_keep_the_root_bound(seed, n, budget):
    # the cuts given to SCIP are the LP's binding ones, a subset of all, and the LP over
    # every arc with only them has the optimum of the LP with all of them
    instance = paper_instance(n, budget, seed=seed)
    every = fixing_from_start(instance, binding_only=False)
    if every is None:
        return
    binding = fixing_from_start(instance)
    assert every.stats["converged"] and binding.stats["converged"]
    assert all(cut in every.cuts for cut in binding.cuts)
    assert binding.stats["cuts_kept"] == len(binding.cuts) <= binding.stats["cuts"]
    full = root_lp(instance, every.cuts)[0].value()
    assert root_lp(instance, binding.cuts)[0].value() == pytest.approx(full, rel=1e-7, abs=1e-7)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10**6), n=st.integers(10, 20), budget=st.floats(2.0, 5.0))
def test_root_lp_stalled_resolves_start_again_and_reach_the_optimum(seed, n, budget):
    # with no iteration allowed from the last basis every re-solve counts as stalled and
    # starts without one: the pricing still ends at the optimum of the LP with its cuts
    import cachetraj.solvers.root_fixing as fixing

    instance = paper_instance(n, budget, seed=seed)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(fixing, "_ITERATIONS_PER_LINE", 0)
        stalled = fixing_from_start(instance, binding_only=False)
    if stalled is None:
        return
    assert stalled.stats["converged"]
    full = root_lp(instance, stalled.cuts)[0].value()
    assert stalled.bound == pytest.approx(full, rel=1e-7, abs=1e-7)


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    n=st.integers(12, 20),
    budget=st.floats(2.0, 5.0),
    solves=st.integers(2, 8),
)
def test_root_fixing_stopped_before_the_pricing_ends_still_bounds_and_keeps(
    seed, n, budget, solves
):
    # the LP "runs out of time" at its solves-th solve, its pricing unfinished (one
    # neighbour per location to start from): the Lagrangian bound of the rounds priced
    # before still bounds the LP over every arc with the cuts found by then, and the
    # optimum, and its fixings keep every better tour
    instance = paper_instance(n, budget, seed=seed)
    best = solve_scip(instance, root_fixing=False, start_time=0.01)
    start_tour = heuristic_start(instance, time_limit=0.05)
    if start_tour is None:
        return
    arcs = list(build_utd_model(instance).A)
    calls = []
    solve = _RootLP.solve

    def stopping(lp, deadline):
        calls.append(None)
        return len(calls) < solves and solve(lp, deadline)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_RootLP, "solve", stopping)
        fixing = root_fixing(instance, arcs, reachable(instance), start_tour, neighbours=1)
    if fixing.bound is None:  # no round priced before the stop: nothing dropped
        assert fixing.keep_arcs.all()
        return
    everything, _ = root_lp(instance, fixing.cuts)  # every arc, the cuts of the stopped run
    assert fixing.certified_bound >= everything.value() - 1e-6
    assert fixing.certified_bound >= best.score - 1e-9
    tour = [instance.index(location) for location in best.tour]
    if best.score > instance.tour_score(start_tour) + 1e-9:
        kept = {arc for arc, keep in zip(arcs, fixing.keep_arcs, strict=True) if keep}
        assert set(zip(tour, tour[1:], strict=False)) <= kept
        assert fixing.keep_visits[tour].all()


# -- one deadline for every phase (no timed assertions: a fake clock on the engine's side) --


class FakeClock:
    """``time.perf_counter`` of the engine's modules, frozen but for the phases that advance
    it."""

    def __init__(self):
        import time

        self.now = time.perf_counter()  # the real clock's reading: HiGHS and SCIP run ahead
        self.perf_counter = lambda: self.now

    def taking(self, seconds: float, function):
        def slow(*args, **kwargs):
            result = function(*args, **kwargs)
            self.now += seconds
            return result

        return slow


@pytest.fixture
def clock(monkeypatch):
    import cachetraj.solvers.branch_and_cut as engine
    import cachetraj.solvers.root_fixing as fixing
    import cachetraj.solvers.translate as translation

    fake = FakeClock()
    for module in (engine, fixing, translation):
        monkeypatch.setattr(module, "time", fake)
    return fake


def scip_limits(monkeypatch) -> list[float]:
    """SCIP's time limit at each start of ``optimize`` (SCIP itself then stops at once)."""
    import cachetraj.solvers.branch_and_cut as engine

    limits, optimize = [], engine.optimize

    def recording(scip):
        limits.append(scip.getParam("limits/time"))
        scip.setRealParam("limits/time", 0.0)
        optimize(scip)

    monkeypatch.setattr(engine, "optimize", recording)
    return limits


def test_scip_gets_what_the_translation_and_rows_left(monkeypatch, clock):
    import cachetraj.solvers.branch_and_cut as engine

    instance = paper_instance(12, 3.0, seed=1)
    monkeypatch.setattr(engine, "translate", clock.taking(3.0, engine.translate))
    add_rows = clock.taking(4.0, engine.SubtourHandler.add_rows)
    monkeypatch.setattr(engine.SubtourHandler, "add_rows", add_rows)
    limits = scip_limits(monkeypatch)
    outcome = solve_model(build_utd_model(instance), time_limit=10.0, cuts=[({1, 2}, 1)])
    # what is left, less a reserve of a tenth of the limit at most
    assert len(limits) == 1 and 10.0 - 3.0 - 4.0 - 1.0 <= limits[0] < 10.0 - 3.0 - 4.0
    assert outcome.status in ("optimal", "time_limit")


def test_no_scip_time_left_is_no_scip(monkeypatch, clock):
    # even with limit 0 SCIP would transform and presolve the model (seconds on large ones)
    import cachetraj.solvers.branch_and_cut as engine

    instance = paper_instance(12, 3.0, seed=1)
    add_rows = clock.taking(20.0, engine.SubtourHandler.add_rows)
    monkeypatch.setattr(engine.SubtourHandler, "add_rows", add_rows)
    limits = scip_limits(monkeypatch)
    outcome = solve_model(build_utd_model(instance), time_limit=10.0, cuts=[({1, 2}, 1)])
    assert limits == [] and outcome.status == "time_limit" and outcome.tour is None


def test_translation_stops_at_the_deadline(monkeypatch):
    import time

    import cachetraj.solvers.branch_and_cut as engine

    instance = paper_instance(12, 3.0, seed=1)
    assert not translate(build_utd_model(instance), deadline=time.perf_counter()).complete
    limits = scip_limits(monkeypatch)
    outcome = solve_model(build_utd_model(instance), time_limit=0.0)
    assert outcome.status == "time_limit" and outcome.tour is None
    assert limits == []  # nothing left to hand SCIP
    assert engine.scip_time_limit(time.perf_counter() - 1.0, 60.0, 100) == 0.0


def test_root_fixing_past_its_deadline_drops_nothing():
    import time

    instance = paper_instance(20, 4.0, seed=2)
    arcs, visits = list(build_utd_model(instance).A), reachable(instance)
    start_tour = heuristic_start(instance, time_limit=0.05)
    fixing = root_fixing(instance, arcs, visits, start_tour, deadline=time.perf_counter())
    assert fixing.stats["rounds"] == 0 and fixing.bound is None
    assert fixing.keep_arcs.all() and (fixing.keep_visits == visits).all()


def test_root_fixing_gets_the_deadline_left_by_the_start_tour(monkeypatch, clock):
    import cachetraj.solvers.branch_and_cut as engine

    instance = paper_instance(30, 5.0, seed=3)
    deadline = clock.now + 10.0
    monkeypatch.setattr(engine, "heuristic_start", clock.taking(9.0, engine.heuristic_start))
    calls = []

    def fixing(*args, **kwargs):
        calls.append(kwargs)
        return root_fixing(*args, **kwargs)

    monkeypatch.setattr(engine, "fix_by_reduced_costs", fixing)
    limits = scip_limits(monkeypatch)
    solve_scip(instance, time_limit=10.0, trivial=False)
    # a fifth of the limit for the cuts and as much for the pricing, but 1 s is left
    assert calls[0]["separate_until"] == deadline and calls[0]["deadline"] == deadline
    assert len(limits) == 1 and 1.0 - 0.1 <= limits[0] < 1.0


def test_out_of_time_after_the_start_tour_is_the_start_tour(monkeypatch, clock):
    import cachetraj.solvers.branch_and_cut as engine

    instance = paper_instance(30, 5.0, seed=3)
    monkeypatch.setattr(engine, "heuristic_start", clock.taking(10.0, engine.heuristic_start))
    monkeypatch.setattr(engine, "fix_by_reduced_costs", None)  # must not be called
    monkeypatch.setattr(engine, "build_utd_model", None)  # nor the model built
    result = solve_scip(instance, time_limit=10.0, trivial=False)
    check_result(instance, result)
    assert result.status == "time_limit"
    assert result.score == result.stats["incumbent_score"] and "nodes" not in result.stats
    assert result.bound >= result.score


def test_scip_gets_what_building_the_model_left(monkeypatch, clock):
    import cachetraj.solvers.branch_and_cut as engine

    instance = paper_instance(30, 5.0, seed=3)
    monkeypatch.setattr(engine, "build_utd_model", clock.taking(6.0, engine.build_utd_model))
    limits = scip_limits(monkeypatch)
    solve_scip(instance, time_limit=10.0, trivial=False, root_fixing=False)
    assert len(limits) == 1 and 4.0 - 1.0 <= limits[0] < 4.0


def test_a_stopped_search_reports_the_root_lp_bound_when_it_is_lower(monkeypatch):
    # SCIP stopped with a weak bound (here: none better than the start's tour plus 1e9):
    # the reported bound is the priced root LP's, which bounds every tour
    import cachetraj.solvers.branch_and_cut as engine
    from cachetraj.solvers.outcome import EngineOutcome

    instance = paper_instance(40, 5.0, seed=4)
    optimum = solve_scip(instance)
    assert optimum.status == "optimal"
    fixings = []

    def fixing(*args, **kwargs):
        fixings.append(root_fixing(*args, **kwargs))
        return fixings[-1]

    def stopped(model, **options):
        return EngineOutcome("time_limit", bound=1e9)

    monkeypatch.setattr(engine, "fix_by_reduced_costs", fixing)
    monkeypatch.setattr(engine, "solve_model", stopped)
    result = solve_scip(instance, time_limit=30.0, trivial=False)
    check_result(instance, result)
    assert fixings[0].bound is not None and result.status == "time_limit"
    assert result.bound == pytest.approx(max(result.score, fixings[0].certified_bound))
    assert optimum.score - 1e-6 <= result.bound < 1e9


def test_a_model_too_large_for_the_time_left_is_not_built(monkeypatch):
    # thousands of locations: the model would not be built and started in time, so the
    # time goes to the root LP and the local search, and the root LP's bound is reported
    import cachetraj.solvers.branch_and_cut as engine

    instance = paper_instance(40, 5.0, seed=4)
    optimum = solve_scip(instance)
    searches = []

    def search_on(instance, tour, deadline, seed):
        searches.append(deadline)
        return search(instance, tour, deadline, seed)

    search = engine._search_on
    monkeypatch.setattr(engine, "_search_on", search_on)
    monkeypatch.setattr(engine, "MODEL_PER_ARC", 1e9)
    monkeypatch.setattr(engine, "build_utd_model", None)  # must not be called
    result = solve_scip(instance, time_limit=5.0, trivial=False, start_time=0.05)
    check_result(instance, result)
    assert result.status == "time_limit" and "nodes" not in result.stats
    assert len(searches) == 1  # the local search got the time the model did not take
    assert result.score == pytest.approx(result.stats["incumbent_score"])
    assert optimum.score - 1e-6 <= result.bound < instance.fixed_score + instance.scores.sum()
