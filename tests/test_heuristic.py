"""The local-search heuristics: checked tours, never above the optimum, deterministic."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from conftest import tiny_instances
from hypothesis import given, settings

from cachetraj import InputError, Instance, check, check_result, paper_instance
from cachetraj.caching import zipf_catalogue
from cachetraj.heuristics import tour_ops
from cachetraj.heuristics.local_search import improve, open_mask
from cachetraj.heuristics.tour_ops import TourData
from cachetraj.io import read_kul
from cachetraj.methods import solve
from cachetraj.solvers.enumerate import solve_brute_force

LOCAL = ("greedy-2opt", "heuristic")


def _iterations(method: str, count: int) -> dict:
    """An iteration budget for the methods that take one (the descent runs to its end)."""
    return {"max_iterations": count} if method == "heuristic" else {}


@settings(max_examples=120, deadline=None)
@given(tiny_instances())
def test_tours_checked_and_never_above_brute_force(instance):
    optimum = solve_brute_force(instance)
    for method in LOCAL:
        result = solve(instance, method, **_iterations(method, 15))
        check_result(instance, result)
        if optimum.status == "infeasible":
            assert result.status == "infeasible"
        else:
            assert result.status == "feasible"
            assert result.score <= optimum.score + 1e-9


@pytest.mark.parametrize(
    ("fixture", "optimum"), [("tiny_closed", 14), ("tiny_path", 12), ("empty_budget", 0)]
)
def test_fixtures_reach_their_optimum(request, fixture, optimum):
    instance = request.getfixturevalue(fixture)
    result = solve(instance, "heuristic", max_iterations=30)
    assert check_result(instance, result).score == pytest.approx(optimum)


def test_all_fit_stops_at_once(all_fit):
    result = solve(all_fit, "heuristic", time_limit=5)
    assert check_result(all_fit, result).score == pytest.approx(24)
    assert result.stats["iterations"] == 0  # nothing left to insert: no search needed


def _length(times, t):
    return float(sum(times[a, b] for a, b in zip(t[:-1], t[1:], strict=False)))


def _shuffled_tour(instance, share=1.0):
    rng = np.random.default_rng(len(instance.ids))
    inner = [int(k) for k in instance.customers]
    rng.shuffle(inner)
    return np.array([instance.start, *inner[: int(len(inner) * share) + 1], instance.end])


def _reversed(t, i, j):
    return np.concatenate((t[: i + 1], t[i + 1 : j + 1][::-1], t[j + 1 :]))


def _moved_segments(t):
    # every tour with one segment of 1 to 3 interior locations moved elsewhere, either way
    interior = len(t) - 2
    for size in range(1, 4):
        for p in range(1, interior - size + 2):
            segment, rest = t[p : p + size], np.concatenate((t[:p], t[p + size :]))
            for at in range(1, len(rest)):
                if at != p:
                    for piece in (segment, segment[::-1]):
                        yield np.concatenate((rest[:at], piece, rest[at:]))


def _assert_local_optimum(times, short):
    base = _length(times, short)
    hops = len(short) - 1
    for i in range(hops):
        for j in range(i + 2, hops):
            assert _length(times, _reversed(short, i, j)) >= base - 1e-7
    for moved in _moved_segments(short):
        assert _length(times, moved) >= base - 1e-7


def _changed(instance, t, rng):
    # the tour after a random change: a location in or out, or a reversed stretch
    inner = list(t[1:-1])
    off = [int(k) for k in instance.customers if k not in t]
    kind = rng.integers(3)
    if kind == 0 and off:
        inner.insert(int(rng.integers(len(inner) + 1)), off[int(rng.integers(len(off)))])
    elif kind == 1 and len(inner) > 1:
        inner.pop(int(rng.integers(len(inner))))
    elif len(inner) > 2:
        i, j = sorted(rng.choice(len(inner) + 1, 2, replace=False))
        inner[i:j] = inner[i:j][::-1]
    return np.array([t[0], *inner, t[-1]])


@settings(max_examples=200, deadline=None)
@given(tiny_instances(max_n=9))
def test_shortening_reaches_a_two_opt_and_or_opt_optimum(instance):
    # judged by brute force over every reversal and every segment move, on the tours the
    # compiled sweeps return, with lengths recomputed here; the workspace carries the last
    # local optimum into the next call, which re-examines only what changed since
    data = TourData.of(instance.times, instance.scores, np.inf)
    rng = np.random.default_rng(len(instance.ids))
    work = tour_ops.workspace(instance.n)
    t = _shuffled_tour(instance, share=0.6)
    for _ in range(4):
        buf = tour_ops.buffer(t, instance.n)
        tour_ops.shorten(data.times, data.near, buf, len(t), data.symmetric, work, np.inf)
        short = buf[: len(t)]
        assert sorted(short) == sorted(t) and short[0] == t[0] and short[-1] == t[-1]
        assert _length(data.times, short) <= _length(data.times, t) + 1e-9
        assert tour_ops.length(data.times, buf, len(t)) == pytest.approx(_length(data.times, short))
        _assert_local_optimum(data.times, short)
        t = _changed(instance, short, rng)


@settings(max_examples=200, deadline=None)
@given(tiny_instances(max_n=9))
def test_swap_reports_its_exact_effect(instance):
    data = TourData.of(instance.times, instance.scores, np.inf)
    t = _shuffled_tour(instance, share=0.5)
    buf = tour_ops.buffer(t, instance.n)
    open_ = np.ones(instance.n, dtype=bool)
    open_[t] = False
    found, position, node, hop, gain, change = tour_ops.best_swap(
        data.times, data.near, data.scores, buf, len(t), open_, np.inf
    )
    if found:
        tour_ops.apply_swap(buf, len(t), position, node, hop)
        moved = buf[: len(t)]
        assert _length(data.times, moved) - _length(data.times, t) == pytest.approx(change)
        assert instance.scores[moved].sum() - instance.scores[t].sum() == pytest.approx(gain)
        assert gain > 1e-9 or change < -1e-9


def _insert_naively(data, t, open_):
    # the ratio insertion recomputed from scratch at every step
    while True:
        candidates = np.flatnonzero(open_)
        if len(candidates) == 0:
            return t
        head, tail = t[:-1], t[1:]
        cost = data.times[head][:, candidates].T + data.times[candidates][:, tail]
        cost = cost - data.times[head, tail][None, :]
        hop = cost.argmin(axis=1)
        cheapest = cost[np.arange(len(candidates)), hop]
        fits = cheapest <= data.budget - _length(data.times, t) + 1e-6
        if not fits.any():
            return t
        ratio = data.scores[candidates] / np.maximum(cheapest, tour_ops.EPS)
        ratio[cheapest <= tour_ops.EPS] = np.inf
        ratio[~fits] = -np.inf
        c = int(ratio.argmax())
        t = np.insert(t, hop[c] + 1, candidates[c])
        open_[candidates[c]] = False


def _open(data, t):
    return open_mask(data.scores, tour_ops.buffer(t, len(data.scores)), len(t))


@settings(max_examples=150, deadline=None)
@given(tiny_instances(max_n=10))
def test_incremental_insertion_matches_recomputed_costs(instance):
    data = TourData.of(instance.times, instance.scores, instance.budget)
    t = np.array([instance.start, instance.end])
    if _length(data.times, t) > instance.budget + 1e-6:
        return
    buf = tour_ops.buffer(t, instance.n)
    slack = instance.budget + 1e-6 - _length(data.times, t)
    state = np.ones(1, dtype=np.uint64)
    m, _ = tour_ops.insert_greedily(
        data.times, data.near, data.scores, buf, 2, _open(data, t), slack, 0.0, state
    )
    assert buf[:m].tolist() == _insert_naively(data, t, _open(data, t)).tolist()


@settings(max_examples=150, deadline=None)
@given(tiny_instances(max_n=10))
def test_cutting_back_fits_the_budget(instance):
    # the loosened-budget perturbation cuts an over-long tour back with drop_until_fits
    data = TourData.of(instance.times, instance.scores, instance.budget)
    t = np.array([instance.start, *instance.customers, instance.end])
    if _length(data.times, t[[0, -1]]) > instance.budget + 1e-6:
        return
    buf = tour_ops.buffer(t, instance.n)
    m = tour_ops.drop_until_fits(data.times, data.scores, buf, len(t), instance.budget + 1e-6)
    cut = buf[:m]
    check(instance, instance.ids_of(cut))
    assert set(cut.tolist()) <= set(t.tolist()) and cut[0] == t[0] and cut[-1] == t[-1]


@settings(max_examples=150, deadline=None)
@given(tiny_instances(max_n=10))
def test_cheapest_stretch_is_the_least_score_run_that_fits(instance):
    # judged against every run of consecutive locations, with lengths recomputed here
    data = TourData.of(instance.times, instance.scores, instance.budget)
    t = _shuffled_tour(instance, share=1.0)
    budget = instance.budget + 1e-6
    buf = tour_ops.buffer(t, instance.n)
    m = tour_ops.drop_cheapest_stretch(data.times, data.scores, buf, len(t), budget)
    cut = buf[:m]
    losses = [
        float(instance.scores[t[a : b + 1]].sum())
        for a in range(1, len(t) - 1)
        for b in range(a, len(t) - 1)
        if _length(data.times, np.concatenate([t[:a], t[b + 1 :]])) <= budget + 1e-9
    ]
    if _length(data.times, t) <= budget or not losses:
        assert cut.tolist() == t.tolist()
        return
    size = len(t) - len(cut)
    first = next(p for p in range(len(cut)) if p == len(cut) - 1 or cut[p] != t[p])
    assert cut.tolist() == np.concatenate([t[:first], t[first + size :]]).tolist()
    lost = float(instance.scores[t[first : first + size]].sum())
    assert lost == pytest.approx(min(losses))
    check(instance, instance.ids_of(cut))


def test_improve_never_loses(tiny_closed):
    data = TourData.of(tiny_closed.times, tiny_closed.scores, tiny_closed.budget)
    buf = tour_ops.buffer(np.array([0, 1, 0]), tiny_closed.n)
    state = np.ones(1, dtype=np.uint64)
    limit = tiny_closed.budget + 1e-6
    work = tour_ops.workspace(tiny_closed.n)
    m = improve(data.problem(), limit, buf, 3, np.inf, work, state)
    checked = check(tiny_closed, tiny_closed.ids_of(buf[:m]))
    assert checked.score >= tiny_closed.scores[[0, 1]].sum()


def _paper_like(n: int, budget: float, seed: int) -> Instance:
    rng = np.random.default_rng(seed)
    coords = np.clip(rng.normal(0, 1, (n, 2)), -1, 1)
    coords[0] = 0
    scores = np.clip(rng.normal(5, 2.5, n), 0, 10)
    return Instance.from_coordinates(coords, scores, budget=budget, speed_kmh=70)


def test_same_seed_same_tour():
    instance = _paper_like(60, 6, seed=1)
    first = solve(instance, "heuristic", seed=4, max_iterations=40)
    again = solve(instance, "heuristic", seed=4, max_iterations=40)
    check_result(instance, first)
    assert first.tour == again.tour
    assert first.stats == again.stats


@pytest.mark.parametrize("seed", range(4))
def test_workers_keep_the_first_search_and_are_reproducible(seed):
    # worker 0 runs the one-worker search (same seed, same iterations): never worse than it
    instance = _paper_like(60, 6, seed=seed)
    alone = solve(instance, "heuristic", seed=seed, max_iterations=15)
    together = solve(instance, "heuristic", seed=seed, max_iterations=15, workers=3)
    again = solve(instance, "heuristic", seed=seed, max_iterations=15, workers=3)
    for result in (alone, together):
        check_result(instance, result)
    assert together.score >= alone.score - 1e-9
    assert together.tour == again.tour
    assert together.stats["workers"] == 3
    assert together.stats["iterations"] == 3 * alone.stats["iterations"]


@pytest.mark.parametrize("workers", [0, -1, 1.5, True])
def test_workers_must_be_a_positive_integer(workers):
    with pytest.raises(InputError, match="workers"):
        solve(_paper_like(10, 6, seed=0), "heuristic", max_iterations=1, workers=workers)


def test_a_cluster_worth_visiting_only_as_a_whole_is_reached():
    # a caching grid point (50 locations, the first file's rewards): the optimum trades four
    # scattered locations for a chain of three whose locations each cost too much detour
    # alone; without chain insertion the search stayed 0.54 % below it in 11 of 16 seeds
    instance = paper_instance(50, budget_min=3.9249523728722124, seed=2)
    catalogue = zipf_catalogue(
        instance, files=20, exponent=0.8, locality=0.5, capacity_fraction=0.05, seed=2
    )
    rewarded = instance.with_scores(catalogue.location_rewards([catalogue.file_index("f1")]))
    optimum = solve(rewarded, "exact", time_limit=60)
    assert optimum.status == "optimal"
    for seed in range(4):
        found = solve(rewarded, "heuristic", seed=seed, max_iterations=3000)
        check_result(rewarded, found)
        assert found.score == pytest.approx(optimum.score, abs=1e-9)


def test_improvements_never_lose_their_start():
    # greedy-2opt starts from the paper's greedy tour, the search from the added-time greedy
    for budget in (4, 8):
        instance = _paper_like(60, budget, seed=2)
        greedy = solve(instance, "greedy")
        improved = solve(instance, "greedy-2opt")
        searched = solve(instance, "heuristic", max_iterations=30)
        for result in (greedy, improved, searched):
            check_result(instance, result)
        assert greedy.score <= improved.score + 1e-9
        assert solve(instance, "greedy-added").score <= searched.score + 1e-9


def test_warm_start_and_time_limit():
    instance = _paper_like(50, 6, seed=5)
    first = solve(instance, "greedy")
    warm = solve(instance, "heuristic", initial=first.tour, time_limit=0.05)
    check_result(instance, warm)
    assert warm.score >= first.score - 1e-9
    rescored = instance.with_scores(instance.scores[::-1])
    again = solve(rescored, "heuristic", initial=warm.tour, max_iterations=10)
    check_result(rescored, again)


def test_infeasible_warm_start_is_an_input_error():
    instance = _paper_like(20, 1, seed=0)
    everything = instance.ids_of([0, *instance.customers, 0])
    with pytest.raises(InputError, match="initial"):
        solve(instance, "heuristic", initial=everything, max_iterations=1)


def test_path_over_budget_is_infeasible():
    instance = Instance.from_coordinates([(0, 0), (5, 0), (1, 1)], [1, 1, 1], budget=4, end=1)
    for method in LOCAL:
        result = solve(instance, method, **_iterations(method, 5))
        assert result.status == "infeasible"
        check_result(instance, result)


def _known_optima(op_dir, prefix):
    with open(op_dir / "known_values.csv", newline="") as handle:
        for row in csv.DictReader(handle):
            if row["set"].startswith(prefix) and row["proven_optimal"] == "true":
                yield op_dir / row["instance"], float(row["best_known"])


def test_tsiligirides_never_above_the_optimum(op_dir):
    gaps = []
    for path, optimum in _known_optima(op_dir, "tsiligirides"):
        instance = read_kul(path)
        result = solve(instance, "heuristic", max_iterations=60)
        score = check_result(instance, result).score
        assert score <= optimum + 1e-6, path.name
        gaps.append((optimum - score) / optimum)
    assert len(gaps) == 49
    # a mean gap, not an exact value: the search is a heuristic
    assert np.mean(gaps) < 0.01


def _scattered(n: int, budget: float, *, end: int = 0, seed: int = 0) -> Instance:
    rng = np.random.default_rng(seed)
    coords = rng.uniform(-1, 1, (n, 2))
    scores = rng.integers(0, 10, n)
    return Instance.from_coordinates(coords, scores, budget=budget, speed_kmh=70, end=end)


@pytest.mark.parametrize("end", [0, 1])
def test_large_instance_without_a_dense_matrix(end):
    instance = _scattered(2000, 6, end=end)
    result = solve(instance, "heuristic", time_limit=2)
    assert instance.metric._matrix is None
    assert result.stats["neighbours"] > 0  # the candidate-list search ran
    checked = check_result(instance, result)
    assert checked.score > instance.fixed_score  # it found something to visit
    assert instance.metric._matrix is None


def test_candidate_lists_on_a_small_instance_match_the_checker():
    # forcing the large-instance path where brute force can still judge it
    for seed in range(5):
        instance = _scattered(11, 3, seed=seed, end=seed % 2)
        result = solve(instance, "heuristic", large=True, max_iterations=5)
        check_result(instance, result)
        assert result.score <= solve_brute_force(instance).score + 1e-9


def test_large_path_over_budget_is_infeasible():
    coords = [(0, 0), (100, 0), (1, 1)]
    instance = Instance.from_coordinates(coords, [1, 1, 1], budget=4, end=1)
    assert solve(instance, "heuristic", large=True).status == "infeasible"


def test_neighbour_lists_exclude_self_and_duplicates_are_fine():
    from cachetraj.heuristics.neighbours import nearest_neighbours

    coords = np.array([(0, 0), (0, 0), (1, 0), (2, 0), (0, 3)], dtype=float)
    instance = Instance.from_coordinates(coords, [0, 1, 1, 1, 1], budget=10)
    near = nearest_neighbours(instance, 2)
    for i, row in enumerate(near.near):
        assert i not in row
    assert near.time[2].tolist() == pytest.approx([1.0, 1.0])  # 2 is 1 away from 0, 1 and 3
    for j in range(instance.n):
        assert all(j in near.near[i] for i in near.reverse(j))
