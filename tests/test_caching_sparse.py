"""Sparse popularity: same numbers as dense, same errors, and the large co-design path."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import InputError, Instance, paper_instance, solve
from cachetraj.caching import Catalogue, load_catalogue, read_popularity, zipf
from cachetraj.caching import io as caching_io
from cachetraj.caching import large as caching_large
from cachetraj.caching.check import check_caching_result
from cachetraj.caching.heuristics import alternating, cache_for_tour, most_popular, popular_cache
from cachetraj.caching.knapsack import best_cache
from cachetraj.caching.large import exact_cache
from cachetraj.caching.model import build_caching_model
from cachetraj.caching.solve import solve_caching
from cachetraj.caching.zipf import zipf_catalogue, zipf_popularity
from cachetraj.check import check_result
from cachetraj.cli import main

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def pair(popularity, **changes) -> tuple[Catalogue, Catalogue]:
    """The same catalogue stored dense and sparse."""
    dense = np.asarray(popularity, dtype=float)
    n, files = dense.shape
    fields = {
        "files": tuple(f"f{k}" for k in range(files)),
        "sizes": np.ones(files),
        "capacity": 2.0,
        "locations": tuple(range(n)),
        "popularity": dense,
        "demand": np.arange(n, dtype=float) + 1,
    }
    fields.update(changes)
    sparse = dict(fields, popularity=scipy.sparse.csr_matrix(fields["popularity"]))
    return Catalogue(**fields), Catalogue(**sparse)


@st.composite
def small_catalogues(draw):
    n = draw(st.integers(2, 7))
    files = draw(st.integers(1, 6))
    cells = draw(
        st.lists(
            st.sampled_from([0.0, 0.0, 0.05, 0.1, 0.2, 0.25]),
            min_size=n * files,
            max_size=n * files,
        )
    )
    popularity = np.array(cells).reshape(n, files)
    popularity /= np.maximum(1.0, popularity.sum(axis=1, keepdims=True))
    integral = draw(st.booleans())
    sizes = draw(
        st.lists(
            st.integers(0, 4) if integral else st.floats(0, 4, allow_nan=False),
            min_size=files,
            max_size=files,
        )
    )
    capacity = draw(st.floats(0, 8, allow_nan=False))
    demand = draw(st.lists(st.sampled_from([0.0, 1.0, 2.5, 4.0]), min_size=n, max_size=n))
    return pair(popularity, sizes=np.array(sizes, dtype=float), capacity=capacity, demand=demand)


@settings(max_examples=60, deadline=None)
@given(small_catalogues(), st.data())
def test_sparse_equals_dense(catalogues, data):
    dense, sparse = catalogues
    assert sparse.is_sparse and not dense.is_sparse
    assert isinstance(sparse.popularity, scipy.sparse.csr_array)
    assert not sparse.popularity.data.flags.writeable
    n, files = dense.n_locations, dense.n_files
    visited = data.draw(st.lists(st.integers(0, n - 1), max_size=2 * n))
    cache = data.draw(st.lists(st.integers(0, files - 1), unique=True))
    assert np.allclose(sparse.weights.toarray(), dense.weights)
    for got, want in zip(sparse.nonzero_weights(), dense.nonzero_weights(), strict=True):
        assert np.array_equal(got, want)
    assert np.allclose(sparse.location_rewards(cache), dense.location_rewards(cache))
    assert np.allclose(sparse.file_values(visited), dense.file_values(visited))
    assert np.allclose(sparse.file_mass(), dense.weights.sum(axis=0))
    assert sparse.reward(visited, cache) == pytest.approx(dense.reward(visited, cache))
    assert sparse.fits(cache) == dense.fits(cache)
    assert popular_cache(sparse) == popular_cache(dense)
    assert cache_for_tour(sparse, visited) == cache_for_tour(dense, visited)
    # the large path's knapsack reaches the same optimum
    values = dense.file_values(visited)
    chosen = exact_cache(values, dense.sizes, dense.capacity)
    assert dense.fits(chosen)
    assert values[chosen].sum() == pytest.approx(
        values[best_cache(values, dense.sizes, dense.capacity)].sum()
    )


def _instance(n: int, seed: int = 3, budget: float = 4.0) -> Instance:
    return paper_instance(n - 1, budget, seed=seed)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize(
    ("method", "options"),
    [
        (alternating, {"tour_method": "greedy"}),
        (alternating, {"tour_method": "heuristic", "tour_time_limit": None, "starts": 3}),
        (most_popular, {"tour_method": "greedy"}),
        (most_popular, {"tour_method": "heuristic"}),
    ],
)
def test_heuristics_sparse_equal_dense(monkeypatch, seed, method, options):
    from cachetraj.caching import planning

    def capped(instance, method, **kwargs):  # iteration-capped: the same tours on both
        kwargs.pop("time_limit", None)
        if method == "heuristic":
            kwargs["max_iterations"] = 20
        return solve(instance, method, **kwargs)

    monkeypatch.setattr(planning, "solve", capped)
    instance = _instance(12, seed)
    dense = zipf_catalogue(instance, files=15, locality=0.5, capacity_fraction=0.2, seed=seed)
    rng = np.random.default_rng(seed)
    thinned = dense.popularity * (rng.random(dense.popularity.shape) < 0.5)
    dense, sparse = pair(
        thinned,
        locations=instance.ids,
        demand=instance.scores,
        sizes=dense.sizes,
        capacity=dense.capacity,
    )
    a = method(instance, dense, seed=seed, **options)
    b = method(instance, sparse, seed=seed, **options)
    assert a.tour == b.tour and a.cache == b.cache
    assert a.score == pytest.approx(b.score)
    for catalogue, result in ((dense, a), (sparse, b)):
        check_caching_result(instance, catalogue, result)


def test_exact_sparse_equals_dense():
    instance = _instance(7, seed=5, budget=3.0)
    dense = zipf_catalogue(instance, files=6, locality=0.7, capacity_fraction=0.35, seed=2)
    dense, sparse = pair(
        dense.popularity * (dense.popularity > 0.1),
        locations=instance.ids,
        demand=instance.scores,
        capacity=dense.capacity,
    )
    assert len(build_caching_model(instance, sparse, rewards="pairs").SERVED) == len(
        build_caching_model(instance, dense, rewards="pairs").SERVED
    )
    a = solve_caching(instance, dense)
    b = solve_caching(instance, sparse)
    assert a.status == b.status == "optimal"
    assert a.score == pytest.approx(b.score)
    check_caching_result(instance, sparse, b)


@pytest.mark.parametrize(
    ("popularity", "words"),
    [
        ([[0, 0], [1.5, 0], [0, 0], [0, 0]], "probability 1.5 of file 'x' at location 'a'"),
        ([[0, 0], [0, -0.1], [0, 0], [0, 0]], "outside [0, 1]"),
        ([[0, 0], [0.6, 0.5], [0, 0], [0, 0]], "'a' sum to 1.1"),
        ([[0, 0]], "expected (4 locations, 2 files)"),
        ([[0, 0], [np.inf, 0], [0, 0], [0, 0]], "finite"),
    ],
)
def test_sparse_rejects_as_dense(popularity, words):
    fields = {
        "files": ("x", "y"),
        "sizes": [1.0, 2.0],
        "capacity": 2.0,
        "locations": ("depot", "a", "b", "c"),
        "demand": [0, 2, 3, 4],
    }
    messages = []
    for stored in (np.array(popularity, dtype=float), scipy.sparse.csr_array(popularity)):
        with pytest.raises(InputError) as caught:
            Catalogue(popularity=stored, **fields)
        assert caught.value.field == "probability"
        messages.append(str(caught.value))
    assert words in messages[0]
    assert messages[0] == messages[1]


def test_sparse_zero_catalogue():
    with pytest.raises(InputError, match="a catalogue needs at least one file"):
        Catalogue(
            files=(),
            sizes=[],
            capacity=1.0,
            locations=("a",),
            popularity=scipy.sparse.csr_array((1, 0)),
            demand=[1.0],
        )


def test_sparse_duplicates_are_summed_and_caller_matrix_untouched():
    coo = scipy.sparse.coo_array(([0.2, 0.3, 0.1], ([0, 0, 1], [1, 1, 0])), shape=(2, 2))
    cat = Catalogue(
        files=("x", "y"),
        sizes=[1, 1],
        capacity=1,
        locations=("a", "b"),
        popularity=coo,
        demand=[1, 1],
    )
    assert cat.popularity.toarray().tolist() == [[0, 0.5], [0.1, 0]]
    assert coo.nnz == 3


def test_file_larger_than_capacity_never_cached():
    # the most requested file does not fit: both paths leave it out, as the dense knapsack does
    popularity = np.array([[0.6, 0.1, 0.1], [0.5, 0.2, 0.0], [0.7, 0.0, 0.2]])
    dense, sparse = pair(popularity, sizes=np.array([5.0, 1.0, 1.0]), capacity=2.0)
    for catalogue in (dense, sparse):
        assert popular_cache(catalogue) == [1, 2]
        assert caching_large.popular(catalogue) == [1, 2]
        assert 0 not in exact_cache(catalogue.file_values([0, 1, 2]), catalogue.sizes, 2.0)


def test_checker_does_not_densify(monkeypatch):
    instance = _instance(20)
    catalogue = zipf_catalogue(instance, files=50, requests=8, locality=0.5, seed=1)
    result = most_popular(instance, catalogue, tour_method="greedy")

    def refuse(*args, **kwargs):
        raise AssertionError("densified")

    for name in ("toarray", "todense"):
        monkeypatch.setattr(scipy.sparse.csr_array, name, refuse)
    assert check_caching_result(instance, catalogue, result) == pytest.approx(result.score)


# -- knapsack -------------------------------------------------------------------------------
@settings(max_examples=80, deadline=None)
@given(
    st.lists(st.floats(0, 10, allow_nan=False), min_size=1, max_size=25),
    st.data(),
    st.sampled_from(["integral", "real", "equal"]),
)
def test_exact_cache_is_exact(value_list, data, kind):
    values = np.array(value_list)
    n = len(values)
    if kind == "integral":
        sizes = np.array(data.draw(st.lists(st.integers(0, 6), min_size=n, max_size=n)), float)
    elif kind == "real":
        sizes = np.array(data.draw(st.lists(st.floats(0.01, 6), min_size=n, max_size=n)))
    else:
        sizes = np.full(n, data.draw(st.sampled_from([0.5, 1.0, 3.0])))
    capacity = data.draw(st.floats(0, float(sizes.sum()) + 1))
    # integral sizes through the reduction too, not only the dynamic programme
    original = caching_large._dp_fits
    caching_large._dp_fits = lambda n, room: False
    try:
        chosen = exact_cache(values, sizes, capacity)
    finally:
        caching_large._dp_fits = original
    reference = best_cache(values, sizes, capacity)
    assert sizes[chosen].sum() <= capacity + 1e-6
    assert len(set(chosen)) == len(chosen)
    assert values[chosen].sum() == pytest.approx(values[reference].sum(), abs=1e-9)


def test_exact_cache_at_scale():
    rng = np.random.default_rng(4)
    values = rng.random(50_000) ** 3
    sizes = rng.integers(1, 11, 50_000).astype(float)
    capacity = 0.02 * sizes.sum()
    chosen = exact_cache(values, sizes, capacity)
    assert sizes[chosen].sum() <= capacity + 1e-6
    # within the fractional (Dantzig) bound
    order = np.argsort(-values / sizes)
    room, bound = capacity, 0.0
    for k in order:
        if sizes[k] > room:
            bound += values[k] * room / sizes[k]
            break
        room -= sizes[k]
        bound += values[k]
    assert values[chosen].sum() <= bound + 1e-9
    assert values[chosen].sum() >= bound - values.max()
    top = exact_cache(values, np.ones(50_000), 1000)
    assert sorted(top) == sorted(np.argsort(-values, kind="stable")[:1000].tolist())


# -- generators and readers -----------------------------------------------------------------
def test_zipf_requests_rows():
    instance = _instance(30)
    cat = zipf_catalogue(instance, files=500, requests=40, locality=0.5, seed=3, exponent=0.9)
    popularity = cat.popularity
    assert cat.is_sparse and popularity.nnz == 30 * 40
    assert np.array_equal(np.diff(popularity.indptr), np.full(30, 40))
    assert np.allclose(popularity.sum(axis=1), 1.0)
    expected = np.arange(1, 41) ** -0.9
    assert np.allclose(np.sort(popularity[[4]].data)[::-1], expected / expected.sum())
    again = zipf_catalogue(instance, files=500, requests=40, locality=0.5, seed=3, exponent=0.9)
    assert (again.popularity != popularity).nnz == 0  # seeded
    shared = zipf_catalogue(instance, files=500, requests=40, locality=0.0, seed=3)
    assert set(shared.popularity.indices.tolist()) == set(range(40))


@pytest.mark.parametrize("locality", [0.3, 0.8, 1.0])
def test_zipf_requests_are_the_dense_rankings_head(monkeypatch, locality):
    # with every file's key drawn in one block, the random numbers are those of the dense
    # generator: the R files requested are its R most popular, in the same order
    n, files, r = 25, 60, 7
    monkeypatch.setattr(zipf, "_candidates", lambda files, r, locality: files)
    monkeypatch.setattr(
        zipf,
        "_uniform_requests",
        lambda n, files, r, rng: zipf._lowest_keys(n, files, r, locality, rng),
    )
    dense = zipf_popularity(n, files, 0.8, locality, np.random.default_rng(5))
    sparse = zipf.zipf_requests(n, files, r, 0.8, locality, np.random.default_rng(5))
    for i in range(n):
        head = np.argsort(-dense[i], kind="stable")[:r]
        row = sparse[[i]]
        assert row.indices[np.argsort(-row.data, kind="stable")].tolist() == head.tolist()


def test_zipf_requests_extension_is_unbiased(monkeypatch):
    # drawing keys for few files first and extending the rows that need it gives the same
    # distribution as drawing them all: compare the mean global position requested
    n, files, r = 3000, 2000, 20
    wide = zipf.zipf_requests(n, files, r, 0.8, 0.6, np.random.default_rng(1))
    monkeypatch.setattr(zipf, "_candidates", lambda files, r, locality: r)
    narrow = zipf.zipf_requests(n, files, r, 0.8, 0.6, np.random.default_rng(2))
    assert narrow.indices.mean() == pytest.approx(wide.indices.mean(), rel=0.03)


@pytest.mark.parametrize("requests", [0, 7, True, 2.5])
def test_zipf_requests_rejects(tmp_path, requests):
    instance = _instance(4)
    table = {"capacity": 1, "zipf": {"files": 6, "requests": requests}}
    with pytest.raises(InputError, match="caching.zipf.requests: must be an integer from 1"):
        load_catalogue(table, tmp_path, instance, instance.scores, "s.toml")


@pytest.fixture
def sparse_tables(monkeypatch):
    monkeypatch.setattr(caching_io, "SPARSE_CELLS", 0)


def test_read_popularity_sparse(tmp_path, sparse_tables):
    path = tmp_path / "p.csv"
    path.write_text("location,file,probability\na,x,0.25\nc,y,1\n\n")
    matrix = read_popularity(path, ("depot", "a", "b", "c"), ("x", "y"))
    assert scipy.sparse.issparse(matrix)
    assert matrix.toarray().tolist() == [[0, 0], [0.25, 0], [0, 0], [0, 1]]


@pytest.mark.parametrize(
    ("rows", "words"),
    [
        ("a,x,0.5\nzz,x,0.5\n", "line 3: location 'zz' is not declared in the scenario"),
        ("a,x,0.5\na,zz,0.5\n", "line 3: file 'zz' is not declared in the files table"),
        ("a,x,0.2\nb,y,0.1\na,x,0.3\n", "line 4: location 'a' and file 'x' listed twice"),
        ("a,x,1.2\n", "line 2: probability 1.2 is outside [0, 1]"),
        ("a,x,-0.2\nzz,x,0.1\n", "line 2: probability -0.2 is outside"),  # the first bad line
        ("a,zz,0.2\na,x,7\n", "line 2: file 'zz'"),
        ("a,x,0.7\na,y,0.7\n", "at location 'a' sum to 1.4"),
        ("a,x,lots\n", "line 2: 'lots' is not a finite number"),
    ],
)
@pytest.mark.parametrize("sparse", [False, True])
def test_read_popularity_errors(tmp_path, monkeypatch, rows, words, sparse):
    if sparse:
        monkeypatch.setattr(caching_io, "SPARSE_CELLS", 0)
    (tmp_path / "f.csv").write_text("file,size\nx,1\ny,1\n")
    (tmp_path / "p.csv").write_text("location,file,probability\n" + rows)
    instance = Instance.from_coordinates(
        [(0, 0), (1, 0), (0, 1), (1, 1)], [0, 2, 3, 4], budget=3.0, ids=["depot", "a", "b", "c"]
    )
    table = {"capacity": 1.0, "files": "f.csv", "popularity": "p.csv"}
    with pytest.raises(InputError) as caught:
        load_catalogue(table, tmp_path, instance, instance.scores, "s.toml")
    assert words in str(caught.value) and "p.csv" in str(caught.value)


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("school,textbook,0.450", "school,cookbook,0.450", "file 'cookbook' is not declared"),
        ("school,textbook,0.450", "school,textbook,1.450", "outside [0, 1]"),
        ("school,textbook,0.450", "schol,textbook,0.450", "location 'schol' is"),
    ],
)
def test_large_path_bad_input_one_line(capsys, tmp_path, sparse_tables, old, new, words):
    for name in ("codesign.toml", "codesign-locations.csv", "codesign-files.csv"):
        shutil.copy(SCENARIOS / name, tmp_path / name)
    text = (SCENARIOS / "codesign-popularity.csv").read_text()
    (tmp_path / "codesign-popularity.csv").write_text(text.replace(old, new, 1))
    status = main(["solve", str(tmp_path / "codesign.toml"), "--method", "alternating"])
    assert status == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("cachetraj: error: ")
    assert words in err and "codesign-popularity.csv" in err


def test_sparse_scenario_solves(monkeypatch):
    from cachetraj.io import load_scenario

    dense = load_scenario(SCENARIOS / "codesign.toml")
    monkeypatch.setattr(caching_io, "SPARSE_CELLS", 0)
    scenario = load_scenario(SCENARIOS / "codesign.toml")
    assert scenario.catalogue.is_sparse and not dense.catalogue.is_sparse
    for method in ("exact", "alternating", "most-popular", "greedy"):
        a = solve_caching(scenario.instance, scenario.catalogue, method=method)
        check_caching_result(scenario.instance, scenario.catalogue, a)
        if method in ("exact", "greedy"):  # deterministic: the same on both storages
            b = solve_caching(dense.instance, dense.catalogue, method=method)
            assert a.score == pytest.approx(b.score) and a.cache == b.cache


# -- the large path -------------------------------------------------------------------------
def test_large_path_smoke():
    instance = paper_instance(300, 6.0, seed=2)
    catalogue = zipf_catalogue(
        instance, files=3000, requests=150, locality=0.5, capacity_fraction=0.03, seed=2
    )
    assert not caching_large.is_large(instance, catalogue)  # 9e5 pairs: asked for
    baseline = most_popular(instance, catalogue, time_limit=1.0, large=True)
    result = alternating(instance, catalogue, time_limit=2.0, seed=1, large=True)
    for res in (baseline, result):
        assert res.stats["large"] and res.status == "feasible"
        check_result(instance, res)
        reward = check_caching_result(instance, catalogue, res)
        assert reward == pytest.approx(res.score)
        assert len(res.cache) == 90
    assert result.runtime_s < 4.0
    # the alternation's first pair is the baseline's tour with its best cache: never worse
    rewards = result.stats["rewards"]
    assert result.score == pytest.approx(max(rewards)) and rewards[1] >= rewards[0] - 1e-9


def test_large_path_chosen_by_size(monkeypatch):
    instance = _instance(15)
    catalogue = zipf_catalogue(instance, files=30, requests=5, locality=0.5, seed=1)
    small = alternating(instance, catalogue, tour_method="greedy")
    assert "large" not in small.stats
    monkeypatch.setattr(caching_large, "LARGE_CELLS", 100)
    for method in ("alternating", "most-popular", "greedy"):
        result = solve_caching(instance, catalogue, method=method, time_limit=0.3)
        assert result.stats["large"]
        check_caching_result(instance, catalogue, result)


def test_large_path_infeasible():
    instance = Instance.from_coordinates(
        [(0, 0), (5, 0), (0, 5)], [0, 1, 1], budget=1.0, start=0, end=1
    )
    catalogue = zipf_catalogue(instance, files=4, requests=2, seed=0)
    for method in (alternating, most_popular):
        result = method(instance, catalogue, time_limit=0.2, large=True)
        assert result.status == "infeasible"
        check_caching_result(instance, catalogue, result)


def test_generated_scale_scenario_loads():
    from cachetraj.io import load_scenario

    scenario = load_scenario(SCENARIOS / "codesign-scale.toml")
    catalogue = scenario.catalogue
    assert scenario.instance.n == 1001 and catalogue.n_files == 10_000
    assert catalogue.is_sparse and catalogue.popularity.nnz == 1001 * 300
    assert caching_large.is_large(scenario.instance, catalogue)


@pytest.mark.slow
def test_scale_case_checked():
    instance = paper_instance(1000, 8.0, seed=1)
    catalogue = zipf_catalogue(
        instance, files=10_000, requests=300, locality=0.5, capacity_fraction=0.02, seed=1
    )
    result = solve_caching(instance, catalogue, method="alternating", time_limit=9.0, seed=1)
    check_result(instance, result)
    check_caching_result(instance, catalogue, result)
    assert result.stats["large"]
