"""One report path: Result rows both ways, the summary and the tour CSV."""

from __future__ import annotations

import csv
import math

import pandas as pd
import pytest

from cachetraj import report
from cachetraj.errors import InputError
from cachetraj.experiments.analysis import result_from_row
from cachetraj.methods import solve
from cachetraj.result import ROW_COLUMNS, Result


def test_rows_round_trip(tiny_closed):
    result = solve(tiny_closed, "brute-force")
    row = result.to_row()
    assert tuple(row) == ROW_COLUMNS
    back = Result.from_row({"method": result.method, **row})
    assert back == Result(**{**back.__dict__, "stats": {}})  # stats are not in rows
    for name in ("status", "tour", "score", "length", "bound", "cache"):
        assert getattr(back, name) == getattr(result, name)
    # a pandas row (NaN for a missing bound) reads back the same way
    frame = pd.DataFrame([{"method": "greedy", **solve(tiny_closed, "greedy").to_row()}])
    again = result_from_row(frame.iloc[0])
    assert again.bound is None and again.status == "feasible"


def test_summary_and_tour_csv(tiny_closed, tmp_path):
    result = solve(tiny_closed, "brute-force")
    text = report.summary(tiny_closed, result)
    assert "status    optimal" in text and "gap 0.00 %" in text and "tour      0 -> 1" in text
    path = tmp_path / "tour.csv"
    report.write_tour_csv(path, tiny_closed, result)
    rows = list(csv.DictReader(path.read_text().splitlines()))
    assert sum(float(r["score"]) for r in rows) == pytest.approx(result.score)
    assert math.isclose(float(rows[-1]["time"]), result.length)
    with pytest.raises(InputError, match="exists"):
        report.write_tour_csv(path, tiny_closed, result)


def test_results_frame_and_parquet(tmp_path):
    import pytest

    from cachetraj import Result, paper_instance, results_frame, solve

    instance = paper_instance(8, 2.0, seed=0)
    results = [solve(instance, "greedy"), solve(instance, "brute-force")]
    frame = results_frame(results)
    assert list(frame["method"]) == ["greedy", "brute-force"]
    assert frame.loc[1, "status"] == "optimal"
    assert frame.loc[0, "tour"] == list(results[0].tour)
    assert isinstance(frame.loc[0, "stats"], dict)
    assert Result.from_row(frame.iloc[1]).score == pytest.approx(results[1].score)
    pytest.importorskip("pyarrow")
    path = tmp_path / "results.parquet"
    frame.drop(columns="stats").to_parquet(path)
    import pandas as pd

    back = pd.read_parquet(path)
    assert list(back["score"]) == pytest.approx(list(frame["score"]))
    assert list(back.loc[0, "tour"]) == list(frame.loc[0, "tour"])
