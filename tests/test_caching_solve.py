"""Caching solves: exact joint optimum vs brute force, special cases, heuristics, checker."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import Instance, TourError, check_result, solve
from cachetraj.caching import CACHING_METHODS, Catalogue, check_cache, solve_caching
from cachetraj.caching.check import check_caching_result
from cachetraj.caching.dominance import file_dominance
from cachetraj.caching.model import build_caching_model
from cachetraj.caching.zipf import zipf_catalogue


def random_problem(
    seed: int, optional: int, files: int, *, closed: bool = True, integral: bool = True
) -> tuple[Instance, Catalogue]:
    """A random tiny instance with a random catalogue (zeros in the popularity included)."""
    rng = np.random.default_rng(seed)
    n = optional + (1 if closed else 2)
    coords = rng.uniform(-1, 1, (n, 2))
    # up to the length of the tour through every location in index order: some fit, some not
    order = np.vstack([coords, coords[:1]]) if closed else coords
    budget = rng.uniform(0.1, 1.0) * np.linalg.norm(np.diff(order, axis=0), axis=1).sum()
    demand = rng.uniform(0, 10, n) * (rng.random(n) < 0.9)
    instance = Instance.from_coordinates(
        coords, demand, budget=budget, end=0 if closed else n - 1, name=f"random {seed}"
    )
    mass = rng.random((n, files)) * (rng.random((n, files)) < 0.7)
    sums = mass.sum(axis=1, keepdims=True)
    popularity = np.divide(mass, sums, out=np.zeros_like(mass), where=sums > 0)
    popularity *= rng.uniform(0.5, 1.0, (n, 1))
    sizes = rng.integers(1, 5, files).astype(float) if integral else rng.uniform(0.5, 3, files)
    catalogue = Catalogue(
        files=tuple(f"f{k}" for k in range(files)),
        sizes=sizes,
        capacity=rng.uniform(0, 1.1) * sizes.sum(),
        locations=instance.ids,
        popularity=popularity,
        demand=demand,
    )
    return instance, catalogue


def brute_force_optimum(instance: Instance, catalogue: Catalogue) -> float | None:
    """Best reward over every cache that fits, each with its exhaustive optimal tour."""
    best = None
    for r in range(catalogue.n_files + 1):
        for cache in itertools.combinations(range(catalogue.n_files), r):
            if catalogue.sizes[list(cache)].sum() > catalogue.capacity + 1e-6:
                continue
            scored = instance.with_scores(catalogue.location_rewards(cache))
            result = solve(scored, "brute-force")
            if result.status == "infeasible":
                return None
            best = result.score if best is None else max(best, result.score)
    return best


def checked(instance: Instance, catalogue: Catalogue, result) -> float:
    """Run both checkers on a caching result; return the recomputed reward."""
    check_result(instance, result)
    return check_caching_result(instance, catalogue, result)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    optional=st.integers(0, 5),
    files=st.integers(1, 4),
    closed=st.booleans(),
    integral=st.booleans(),
    rewards=st.sampled_from(["location", "pairs"]),
    warm_start=st.booleans(),
    dominance=st.booleans(),
    leave_start=st.booleans(),
)
def test_exact_equals_brute_force(
    seed, optional, files, closed, integral, rewards, warm_start, dominance, leave_start
):
    instance, catalogue = random_problem(seed, optional, files, closed=closed, integral=integral)
    expected = brute_force_optimum(instance, catalogue)
    result = solve_caching(
        instance,
        catalogue,
        method="exact",
        start_tour_method="greedy",
        rewards=rewards,
        warm_start=warm_start,
        dominance=dominance,
        leave_start=leave_start,
    )
    if expected is None:
        assert result.status == "infeasible"
        return
    assert result.status == "optimal"
    assert checked(instance, catalogue, result) == pytest.approx(expected, abs=1e-6)
    assert result.bound == pytest.approx(expected, abs=1e-6)
    for method, options in (
        ("joint", {"max_rounds": 5}),
        ("alternating", {"tour_method": "greedy"}),
        ("most-popular", {"tour_method": "greedy"}),
        ("greedy", {}),
    ):
        heuristic = solve_caching(instance, catalogue, method=method, **options)
        assert checked(instance, catalogue, heuristic) <= expected + 1e-6


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    optional=st.integers(0, 5),
    files=st.integers(1, 3),
    rewards=st.sampled_from(["location", "pairs"]),
)
def test_highs_loop_engine_equals_brute_force(seed, optional, files, rewards):
    instance, catalogue = random_problem(seed, optional, files)
    result = solve_caching(
        instance, catalogue, engine="highs-loop", start_tour_method="greedy", rewards=rewards
    )
    assert result.status == "optimal"
    expected = brute_force_optimum(instance, catalogue)
    assert checked(instance, catalogue, result) == pytest.approx(expected, abs=1e-6)


@pytest.fixture(scope="module")
def medium() -> tuple[Instance, Catalogue]:
    rng = np.random.default_rng(7)
    coords = np.vstack([[0, 0], rng.uniform(-1, 1, (11, 2))])
    instance = Instance.from_coordinates(coords, rng.uniform(0, 10, 12), budget=3.5)
    return instance, zipf_catalogue(instance, files=6, locality=0.6, sizes="uniform", seed=2)


def utd_scores(catalogue: Catalogue) -> np.ndarray:
    """``demand_i * sum_f P[i, f]``: the UTD scores of a cache holding every file."""
    return catalogue.demand * catalogue.popularity.sum(axis=1)


def test_whole_catalogue_fits_is_utd(medium):
    instance, catalogue = medium
    catalogue = catalogue.with_capacity(catalogue.total_size)
    scored = instance.with_scores(utd_scores(catalogue))
    joint = solve_caching(instance, catalogue)
    assert checked(instance, catalogue, joint) == pytest.approx(solve(scored, "exact").score)
    assert joint.status == "optimal"
    baseline = solve_caching(instance, catalogue, method="greedy")
    utd_greedy = solve(scored, "greedy")
    assert baseline.tour == utd_greedy.tour
    assert checked(instance, catalogue, baseline) == pytest.approx(utd_greedy.score)


def test_one_file_is_utd(medium):
    instance, full = medium
    catalogue = Catalogue(
        files=("only",),
        sizes=[3.0],
        capacity=3.0,
        locations=instance.ids,
        popularity=full.popularity[:, :1],
        demand=full.demand,
    )
    scored = instance.with_scores(utd_scores(catalogue))
    joint = solve_caching(instance, catalogue)
    assert joint.cache == ("only",)
    assert checked(instance, catalogue, joint) == pytest.approx(solve(scored, "exact").score)
    too_small = solve_caching(instance, catalogue.with_capacity(2.0))
    assert too_small.status == "optimal" and too_small.cache == () and too_small.score == 0


def test_capacity_zero_earns_nothing(medium):
    instance, catalogue = medium
    empty = catalogue.with_capacity(0.0)
    for method in CACHING_METHODS:
        result = solve_caching(instance, empty, method=method)
        assert result.cache == ()
        assert checked(instance, empty, result) == 0.0
    assert solve_caching(instance, empty).bound == 0.0


def test_free_files_are_always_cached():
    instance, catalogue = random_problem(3, 3, 3)
    free = Catalogue(
        files=catalogue.files,
        sizes=[0.0, 0.0, 0.0],
        capacity=0.0,
        locations=instance.ids,
        popularity=catalogue.popularity,
        demand=catalogue.demand,
    )
    result = solve_caching(instance, free)
    valued = free.file_values(range(instance.n)) > 0
    assert result.cache == tuple(f for f, v in zip(free.files, valued, strict=True) if v)
    assert checked(instance, free, result) == pytest.approx(brute_force_optimum(instance, free))


def test_heuristics_and_gain(medium):
    instance, catalogue = medium
    exact = solve_caching(instance, catalogue)
    optimum = checked(instance, catalogue, exact)
    assert exact.status == "optimal" and exact.gap == 0.0
    baseline = checked(instance, catalogue, solve_caching(instance, catalogue, method="greedy"))
    alternating = solve_caching(instance, catalogue, method="alternating", tour_method="greedy")
    # the alternation starts from the baseline's cache and tour, then only improves
    assert baseline <= checked(instance, catalogue, alternating) <= optimum + 1e-9
    assert alternating.stats["rounds"] >= 2
    popular = solve_caching(instance, catalogue, method="most-popular")
    assert checked(instance, catalogue, popular) <= optimum + 1e-9
    ils = solve_caching(instance, catalogue, method="alternating", tour_time_limit=0.05)
    assert ils.stats["tour_method"] == "heuristic"
    assert checked(instance, catalogue, ils) <= optimum + 1e-9


def test_time_limit_reports_bound():
    rng = np.random.default_rng(11)
    coords = np.vstack([[0, 0], rng.uniform(-1, 1, (29, 2))])
    instance = Instance.from_coordinates(coords, rng.uniform(0, 10, 30), budget=4.0)
    catalogue = zipf_catalogue(instance, files=30, locality=0.5, seed=1)
    for engine in ("scip", "highs-loop"):
        result = solve_caching(instance, catalogue, engine=engine, time_limit=0.5)
        assert result.status == "time_limit"
        assert result.bound >= result.score and result.gap is not None
        assert result.runtime_s < 5
        checked(instance, catalogue, result)


def test_path_infeasible():
    instance = Instance.from_coordinates([(0, 0), (5, 0)], [1, 1], budget=1.0, end=1)
    catalogue = Catalogue(("f",), [1.0], 1.0, instance.ids, [[0.5], [0.5]], [1, 1])
    for method in CACHING_METHODS:
        result = solve_caching(instance, catalogue, method=method)
        assert result.status == "infeasible"
        checked(instance, catalogue, result)


def test_path_over_budget_directly_but_not_through_a_detour():
    times = [[0, 1, 3], [1, 0, 1], [3, 1, 0]]  # 0 -> 2 takes 3, 0 -> 1 -> 2 takes 2
    instance = Instance.from_matrix(times, [1, 1, 1], budget=2, end=2)
    catalogue = Catalogue(("f",), [1.0], 1.0, instance.ids, [[0.5], [0.5], [0.5]], [1, 1, 1])
    for engine in ("scip", "highs-loop"):
        result = solve_caching(instance, catalogue, engine=engine)
        assert result.status == "optimal" and result.tour == (0, 1, 2)
        assert checked(instance, catalogue, result) == pytest.approx(1.5)


def leaves_start(model) -> bool:
    """Whether the model's ``start_once`` row makes the tour leave its start."""
    row = model.start_once
    return len(row) == 1 and row.active and row.equality and row.lower == 1


def test_leave_start_only_where_a_round_trip_fits(medium):
    instance, catalogue = medium
    assert leaves_start(build_caching_model(instance, catalogue, leave_start=True))
    assert not leaves_start(build_caching_model(instance, catalogue))
    nearest = np.sort(instance.times[0] + instance.times[:, 0])[1]
    short = instance.with_budget(0.99 * nearest)  # every location: farther than there and back
    assert not leaves_start(build_caching_model(short, catalogue, leave_start=True))
    timed = catalogue.with_rate(1.0)  # delivery time may make staying home the best plan
    assert not leaves_start(build_caching_model(instance, timed, leave_start=True))


def test_model_is_built_on_utd(medium):
    instance, catalogue = medium
    for rewards, own in (
        ("pairs", {"served", "served_visit", "served_cache", "served_capacity"}),
        ("location", {"reward_at", "reward_visit", "reward_cache"}),
    ):
        model = build_caching_model(instance, catalogue, rewards=rewards)
        assert not model.objective.active and model.reward.active
        assert len(model.subtour_cuts) == 0
        assert {"x", "y", "flow_in", "flow_out", "budget_limit", "cached"} | own <= {
            component.local_name for component in model.component_objects()
        }
    pairs = build_caching_model(instance, catalogue, rewards="pairs")
    assert all(catalogue.weights[i, f] > 0 for i, f in pairs.SERVED)
    with pytest.raises(ValueError, match="unknown reward form 'dense'"):
        build_caching_model(instance, catalogue, rewards="dense")


@pytest.mark.parametrize("seed", [1, 2])
def test_location_form_equals_caches_times_utd(seed):
    """Mid-size: the location form's optimum (reward cuts separated) equals the best over
    every cache of the exact UTD optimum of that cache's rewards, which never builds the
    joint model."""
    rng = np.random.default_rng(seed)
    coords = np.vstack([[0, 0], rng.uniform(-1, 1, (19, 2))])
    instance = Instance.from_coordinates(coords, rng.uniform(0, 10, 20), budget=3.0)
    catalogue = zipf_catalogue(instance, files=7, locality=0.7, sizes="uniform", seed=seed)
    result = solve_caching(instance, catalogue, seed=seed)
    assert result.status == "optimal"
    best = 0.0
    for r in range(catalogue.n_files + 1):
        for cache in itertools.combinations(range(catalogue.n_files), r):
            if catalogue.fits(cache):
                scored = instance.with_scores(catalogue.location_rewards(cache))
                best = max(best, solve(scored, "exact").score)
    assert checked(instance, catalogue, result) == pytest.approx(best, abs=1e-6)
    pairs = solve_caching(instance, catalogue, seed=seed, rewards="pairs")
    assert pairs.score == pytest.approx(best, abs=1e-6)


def test_misaligned_catalogue_rejected(medium):
    instance, catalogue = medium
    other = instance.with_scores(instance.scores)
    shuffled = Catalogue(
        files=catalogue.files,
        sizes=catalogue.sizes,
        capacity=catalogue.capacity,
        locations=tuple(reversed(catalogue.locations)),
        popularity=catalogue.popularity,
        demand=catalogue.demand,
    )
    with pytest.raises(ValueError, match="not the instance's locations"):
        solve_caching(other, shuffled)
    with pytest.raises(ValueError, match="unknown caching method 'magic'"):
        solve_caching(instance, catalogue, method="magic")
    with pytest.raises(ValueError, match="unknown exact engine 'gurobi'"):
        solve_caching(instance, catalogue, engine="gurobi")


def test_check_cache_rejects(medium):
    instance, catalogue = medium
    result = solve_caching(instance, catalogue, method="greedy")
    tour, cache = result.tour, result.cache
    assert check_cache(instance, catalogue, tour, cache) == pytest.approx(result.score)
    with pytest.raises(TourError, match="unknown file id 'nope'"):
        check_cache(instance, catalogue, tour, (*cache, "nope"))
    with pytest.raises(TourError, match="cached twice"):
        check_cache(instance, catalogue, tour, (*cache, cache[0]))
    with pytest.raises(TourError, match="over the capacity"):
        check_cache(instance, catalogue, tour, catalogue.files)
    with pytest.raises(TourError, match="unknown location id"):
        check_cache(instance, catalogue, (*tour[:-1], "nowhere", tour[-1]), cache)
    with pytest.raises(TourError, match="reported reward"):
        check_caching_result(
            instance, catalogue, type(result)(**{**result.__dict__, "score": result.score + 1})
        )


def test_shared_ranking_separates(medium):
    """With one ranking everywhere (locality 0) the reward is (tour demand) x (cache mass):
    the optimum is the UTD optimum on demand times the best knapsack, the most-popular cache."""
    instance, _ = medium
    catalogue = zipf_catalogue(instance, files=8, locality=0.0, sizes="uniform", seed=5)
    joint = solve_caching(instance, catalogue)
    utd = solve(instance.with_scores(catalogue.demand), "exact")
    popular = solve_caching(instance, catalogue, method="most-popular", tour_method="exact")
    mass = catalogue.popularity[0, [catalogue.file_index(f) for f in popular.cache]].sum()
    assert checked(instance, catalogue, joint) == pytest.approx(utd.score * mass)
    assert checked(instance, catalogue, popular) == pytest.approx(joint.score)


def test_joint_is_reproducible_and_at_least_most_popular(medium):
    instance, catalogue = medium
    first = solve_caching(instance, catalogue, method="joint", seed=3, max_rounds=40)
    again = solve_caching(instance, catalogue, method="joint", seed=3, max_rounds=40)
    assert (first.tour, first.cache, first.score) == (again.tour, again.cache, again.score)
    assert first.stats["rounds"] == 40
    optimum = checked(instance, catalogue, solve_caching(instance, catalogue))
    assert checked(instance, catalogue, first) <= optimum + 1e-9
    popular = solve_caching(instance, catalogue, method="most-popular", tour_method="exact")
    assert first.score >= checked(instance, catalogue, popular) - 1e-9


def test_joint_time_limit_is_the_search_time():
    rng = np.random.default_rng(5)
    coords = np.vstack([[0, 0], rng.uniform(-1, 1, (40, 2))])
    instance = Instance.from_coordinates(coords, rng.uniform(0, 10, 41), budget=5.0)
    catalogue = zipf_catalogue(instance, files=60, locality=0.8, seed=5)
    result = solve_caching(instance, catalogue, method="joint", time_limit=0.3)
    checked(instance, catalogue, result)
    assert result.stats["rounds"] > 0  # loading compiled code is not charged to the search


def test_dominance_keeps_one_of_identical_files():
    """Two identical files and room for one: exactly one may go, and the optimum stays."""
    instance = Instance.from_coordinates([(0, 0), (0.5, 0), (0, 0.5)], [1, 1, 1], budget=3.0)
    column = [[0.2], [0.3], [0.1]]
    catalogue = Catalogue(
        files=("a", "b", "c"),
        sizes=[1.0, 1.0, 1.0],
        capacity=1.0,
        locations=instance.ids,
        popularity=np.hstack([column, column, [[0.0], [0.1], [0.4]]]),
        demand=[1.0, 1.0, 1.0],
    )
    reduction = file_dominance(catalogue, np.arange(3))
    assert reduction.excluded == (1,)  # b equals a, which comes first; c is not dominated
    assert solve_caching(instance, catalogue).score == pytest.approx(0.6)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), files=st.integers(2, 7))
def test_dominance_keeps_an_optimal_cache(seed, files):
    """Every location visited: the best cache obeying the reductions is the best cache."""
    instance, catalogue = random_problem(seed, 3, files)
    reduction = file_dominance(catalogue, np.arange(instance.n))
    everyone = range(instance.n)
    best = kept = 0.0
    for r in range(files + 1):
        for cache in itertools.combinations(range(files), r):
            if not catalogue.fits(cache):
                continue
            reward = catalogue.reward(everyone, cache)
            best = max(best, reward)
            chosen = set(cache)
            if not chosen & set(reduction.excluded) and all(
                g in chosen for f, g in reduction.rows if f in chosen
            ):
                kept = max(kept, reward)
    assert kept == pytest.approx(best)
    canonical = reduction.canonical(catalogue, list(everyone))
    assert catalogue.fits(canonical) and not set(canonical) & set(reduction.excluded)
    assert all(g in canonical for f, g in reduction.rows if f in canonical)
    assert catalogue.reward(everyone, canonical) == pytest.approx(best)


def test_joint_takes_the_sparse_path_at_scale(monkeypatch, medium):
    from cachetraj.caching import large

    instance, catalogue = medium
    monkeypatch.setattr(large, "LARGE_CELLS", 10)  # this instance now counts as large
    result = solve_caching(instance, catalogue, method="joint", time_limit=0.5)
    assert result.method == "joint" and result.stats["large"] is True
    checked(instance, catalogue, result)


def test_scip_engine_branches_with_the_joint_models_reliability(monkeypatch, medium):
    import cachetraj.solvers.branch_and_cut as branch_and_cut
    from cachetraj.caching.exact import RELIABILITY

    seen = []
    original = branch_and_cut.solve_scip_model

    def recording(*args, **kwargs):
        seen.append(kwargs["reliability"])
        return original(*args, **kwargs)

    monkeypatch.setattr(branch_and_cut, "solve_scip_model", recording)
    instance, catalogue = medium
    result = solve_caching(instance, catalogue, method="exact", start_tour_method="greedy")
    assert seen == [RELIABILITY]
    assert result.status == "optimal"
    checked(instance, catalogue, result)
