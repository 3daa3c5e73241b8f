"""Caching data: catalogue validation, CSV and scenario readers, Zipf generator, knapsack."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import InputError, Instance
from cachetraj.caching import Catalogue, load_catalogue, read_files, read_popularity
from cachetraj.caching.knapsack import best_cache
from cachetraj.caching.zipf import zipf_catalogue, zipf_popularity


@pytest.fixture
def instance() -> Instance:
    coords = [(0, 0), (1, 0), (0, 1), (1, 1)]
    return Instance.from_coordinates(coords, [0, 2, 3, 4], budget=3.0, ids=["depot", "a", "b", "c"])


def catalogue(**changes) -> Catalogue:
    fields = {
        "files": ("x", "y"),
        "sizes": [1.0, 2.0],
        "capacity": 2.0,
        "locations": ("depot", "a", "b", "c"),
        "popularity": [[0, 0], [0.5, 0.5], [0.2, 0.0], [0.0, 1.0]],
        "demand": [0, 2, 3, 4],
    }
    fields.update(changes)
    return Catalogue(**fields)


def test_catalogue_rewards():
    cat = catalogue()
    assert cat.location_rewards([1]).tolist() == [0.0, 1.0, 0.0, 4.0]
    assert cat.file_values([0, 1, 2]).tolist() == pytest.approx([1.6, 1.0])
    assert cat.reward([0, 1, 2, 1], [0, 1]) == pytest.approx(2.6)  # repeated visits count once
    assert cat.fits([1]) and not cat.fits([0, 1])
    assert cat.files_of([1, 0]) == ("x", "y")


@pytest.mark.parametrize(
    ("changes", "field", "words"),
    [
        ({"popularity": [[0, 0], [1.5, 0], [0, 0], [0, 0]]}, "probability", "outside [0, 1]"),
        ({"popularity": [[0, 0], [-0.1, 0], [0, 0], [0, 0]]}, "probability", "outside [0, 1]"),
        ({"popularity": [[0, 0], [0.6, 0.5], [0, 0], [0, 0]]}, "probability", "'a' sum to 1.1"),
        ({"popularity": [[0, 0]]}, "probability", "expected (4 locations, 2 files)"),
        ({"sizes": [1.0, -2.0]}, "size", "file 'y' has a negative size"),
        ({"sizes": [1.0]}, "size", "1 sizes for 2 files"),
        ({"capacity": -1.0}, "capacity", "non-negative"),
        ({"capacity": float("nan")}, "capacity", "finite"),
        ({"files": ("x", "x")}, "file", "duplicate file id 'x'"),
        ({"files": (), "sizes": [], "popularity": np.zeros((4, 0))}, "file", "at least one"),
        ({"demand": [0, -1, 3, 4]}, "demand", "location 'a' has a negative demand"),
        ({"demand": [0, 1]}, "demand", "2 demands for 4 locations"),
    ],
)
def test_catalogue_rejects(changes, field, words):
    with pytest.raises(InputError) as caught:
        catalogue(**changes)
    assert caught.value.field == field
    assert words in str(caught.value)


def test_row_sum_tolerance():
    catalogue(popularity=[[0, 0], [0.5, 0.5 + 1e-12], [0, 0], [0, 0]])


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_read_tables(tmp_path, instance):
    files = write(tmp_path / "f.csv", "file,size\nx,1\ny, 2.5\n\n")
    ids, sizes = read_files(files)
    assert ids == ("x", "y") and sizes.tolist() == [1.0, 2.5]
    pop = write(tmp_path / "p.csv", "location,file,probability\na,x,0.25\nc,y,1\n")
    matrix = read_popularity(pop, instance.ids, ids)
    assert matrix.tolist() == [[0, 0], [0.25, 0], [0, 0], [0, 1]]  # missing pairs are 0


@pytest.mark.parametrize(
    ("files", "popularity", "words"),
    [
        ("file,size\nx,1\nx,2\n", None, "f.csv: file: line 3: duplicate file id 'x'"),
        ("file,size\nx,-1\n", None, "f.csv: size: line 2: file 'x' has a negative size -1"),
        ("file,size\nx,big\n", None, "f.csv: size: line 2: 'big' is not a finite number"),
        ("file,bytes\nx,1\n", None, "f.csv: missing column(s) size; found file, bytes"),
        ("file,size\n", None, "f.csv: no files listed"),
        (None, "location,file,probability\nzz,x,0.5\n", "location 'zz' is not declared"),
        (None, "location,file,probability\na,zz,0.5\n", "file 'zz' is not declared"),
        (None, "location,file,probability\na,x,1.2\n", "line 2: probability 1.2 is outside"),
        (None, "location,file,probability\na,x,0.2\na,x,0.3\n", "line 3: location 'a' and"),
        (None, "location,file,probability\na,x,0.7\na,y,0.7\n", "at location 'a' sum to 1.4"),
        (None, "location,file\na,x\n", "p.csv: missing column(s) probability"),
    ],
)
def test_scenario_tables_reject(tmp_path, instance, files, popularity, words):
    write(tmp_path / "f.csv", files or "file,size\nx,1\ny,1\n")
    write(tmp_path / "p.csv", popularity or "location,file,probability\na,x,0.5\n")
    table = {"capacity": 1.0, "files": "f.csv", "popularity": "p.csv"}
    with pytest.raises(InputError) as caught:
        load_catalogue(table, tmp_path, instance, instance.scores, "s.toml")
    assert words in str(caught.value)


def test_missing_table_file(tmp_path, instance):
    table = {"capacity": 1.0, "files": "nope.csv", "popularity": "p.csv"}
    with pytest.raises(InputError, match="nope.csv: file not found"):
        load_catalogue(table, tmp_path, instance, instance.scores, "s.toml")


def test_table_not_utf8(tmp_path, instance):
    (tmp_path / "f.csv").write_bytes(b"file,size\n\xff,1\n")
    write(tmp_path / "p.csv", "location,file,probability\na,x,0.5\n")
    table = {"capacity": 1.0, "files": "f.csv", "popularity": "p.csv"}
    with pytest.raises(InputError, match="f.csv: not a UTF-8 text file"):
        load_catalogue(table, tmp_path, instance, instance.scores, "s.toml")


@pytest.mark.parametrize(
    ("table", "words"),
    [
        ({"capacity": 1, "zipf": {"files": 3}, "size": 2}, "s.toml: caching.size: unknown key"),
        ({"zipf": {"files": 3}}, "exactly one of capacity and capacity_fraction"),
        ({"capacity": 1, "capacity_fraction": 0.5, "zipf": {"files": 3}}, "exactly one"),
        ({"capacity": -1, "zipf": {"files": 3}}, "caching.capacity: must be non-negative"),
        ({"capacity": "big", "zipf": {"files": 3}}, "caching.capacity: must be a number"),
        ({"capacity_fraction": 1.5, "zipf": {"files": 3}}, "must be in [0, 1]"),
        ({"capacity": 1}, "caching.files: missing"),
        ({"capacity": 1, "files": "f.csv", "zipf": {"files": 3}}, "not both"),
        ({"capacity": 1, "zipf": {"files": 0}}, "caching.zipf.files: must be a positive integer"),
        ({"capacity": 1, "zipf": {"files": 3, "locality": 2}}, "caching.zipf.locality"),
        ({"capacity": 1, "zipf": {"files": 3, "exponent": -1}}, "caching.zipf.exponent"),
        ({"capacity": 1, "zipf": {"files": 3, "sizes": "big"}}, "unknown size kind 'big'"),
        ({"capacity": 1, "zipf": {"files": 3, "alpha": 1}}, "caching.zipf.alpha: unknown key"),
        ({"capacity": 1, "zipf": {"exponent": 1}}, "caching.zipf.files: missing"),
        ({"capacity": 1, "zipf": {"files": 3, "seed": -2}}, "caching.zipf.seed"),
        ({"capacity": 1, "zipf": 3}, "caching.zipf: must be a table"),
    ],
)
def test_caching_table_rejects(tmp_path, instance, table, words):
    with pytest.raises(InputError) as caught:
        load_catalogue(table, tmp_path, instance, instance.scores, "s.toml")
    assert words in str(caught.value)


def test_zipf_table(tmp_path, instance):
    table = {"capacity_fraction": 0.5, "zipf": {"files": 6, "locality": 0.3, "seed": 4}}
    cat = load_catalogue(table, tmp_path, instance, np.array([0, 1, 1, 1.0]), "s.toml")
    assert cat.n_files == 6 and cat.capacity == pytest.approx(3.0)
    assert cat.demand.tolist() == [0, 1, 1, 1]
    assert np.allclose(cat.popularity.sum(axis=1), 1.0)


def test_zipf_rows_are_zipf():
    rng = np.random.default_rng(0)
    popularity = zipf_popularity(5, 8, 1.0, 0.5, rng)
    expected = np.arange(1, 9) ** -1.0 / np.sum(np.arange(1, 9) ** -1.0)
    for row in popularity:
        assert np.allclose(np.sort(row)[::-1], expected)


def test_zipf_locality_extremes():
    rng = np.random.default_rng(1)
    shared = zipf_popularity(6, 10, 0.8, 0.0, rng)
    assert (shared == shared[0]).all()
    assert (np.diff(shared[0]) < 0).all()  # file order is the global ranking
    independent = zipf_popularity(200, 10, 0.8, 1.0, rng)
    top = np.argmax(independent, axis=1)
    assert len(set(top.tolist())) == 10  # every file is somebody's favourite
    halfway = zipf_popularity(200, 10, 0.8, 0.5, rng)
    favourites = np.bincount(np.argmax(halfway, axis=1), minlength=10)
    assert favourites[0] > favourites[-1]  # still biased towards the global ranking


def test_zipf_catalogue_seeded(instance):
    one = zipf_catalogue(instance, files=7, locality=0.5, sizes="uniform", seed=3)
    two = zipf_catalogue(instance, files=7, locality=0.5, sizes="uniform", seed=3)
    other = zipf_catalogue(instance, files=7, locality=0.5, sizes="uniform", seed=4)
    assert np.array_equal(one.popularity, two.popularity)
    assert np.array_equal(one.sizes, two.sizes)
    assert not np.array_equal(one.popularity, other.popularity)
    assert set(one.sizes.tolist()) <= set(range(1, 11))
    assert one.capacity == pytest.approx(0.2 * one.total_size)
    assert one.demand.tolist() == instance.scores.tolist()
    assert zipf_catalogue(instance, files=3, capacity=2.5).capacity == 2.5


def brute_knapsack(values, sizes, capacity) -> float:
    best = 0.0
    for r in range(len(values) + 1):
        for subset in itertools.combinations(range(len(values)), r):
            if sum(sizes[k] for k in subset) <= capacity + 1e-6:
                best = max(best, sum(values[k] for k in subset))
    return best


@settings(max_examples=150, deadline=None)
@given(
    values=st.lists(st.floats(0, 10), min_size=1, max_size=9),
    data=st.data(),
    integral=st.booleans(),
)
def test_knapsack_is_exact(values, data, integral):
    n = len(values)
    size = st.integers(0, 6).map(float) if integral else st.floats(0, 6)
    sizes = data.draw(st.lists(size, min_size=n, max_size=n))
    capacity = data.draw(st.floats(0, 15))
    chosen = best_cache(np.array(values), np.array(sizes), capacity)
    assert len(set(chosen)) == len(chosen)
    assert sum(sizes[k] for k in chosen) <= capacity + 1e-6
    assert all(values[k] > 0 for k in chosen)
    assert sum(values[k] for k in chosen) == pytest.approx(brute_knapsack(values, sizes, capacity))
