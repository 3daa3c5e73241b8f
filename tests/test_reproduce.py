"""``cachetraj reproduce`` on tiny settings writes its CSVs and figure, with checked tours."""

from __future__ import annotations

import pandas as pd
import pytest

from cachetraj import Result, check_result
from cachetraj.cli import main
from cachetraj.experiments.paper import PAPER_TABLE1, fig2_summary, pair_runs, table1
from cachetraj.experiments.store import read_results
from cachetraj.generate import paper_instance

TINY = ["--topologies", "2", "--n", "7", "--budgets", "2,5", "--time-limit", "60", "--quiet"]


def _check_tours(runs: pd.DataFrame, n: int) -> None:
    for row in runs.itertuples():
        instance = paper_instance(n, row.budget, seed=row.seed)
        result = Result(
            method=row.method,
            status=row.status,
            tour=row.tour,
            score=row.score,
            length=row.length,
            bound=None if pd.isna(row.bound) else row.bound,
        )
        check_result(instance, result)


def test_reproduce_fig2_tiny_writes_csv_and_png(tmp_path, capsys):
    assert main(["reproduce", "fig2", *TINY, "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "mean gap %" in printed and "proven" in printed
    runs = read_results(tmp_path / "fig2-runs.csv")
    assert len(runs) == 2 * 2 * 2
    assert set(runs["method"]) == {"greedy", "exact"}
    assert (runs.loc[runs["method"] == "exact", "status"] == "optimal").all()
    _check_tours(runs, n=7)
    paired = pair_runs(runs)
    assert (paired["score"] <= paired["score_exact"] + 1e-9).all()
    assert (paired["gap"] >= -1e-12).all()
    summary = pd.read_csv(tmp_path / "fig2-summary.csv")
    pd.testing.assert_frame_equal(summary, fig2_summary(runs), check_dtype=False)
    assert list(summary["proven"]) == [2, 2]
    png = (tmp_path / "fig2.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000

    # started again, it resumes: nothing is re-run
    before = (tmp_path / "fig2-runs.csv").read_bytes()
    assert main(["reproduce", "fig2", *TINY, "--out", str(tmp_path)]) == 0
    assert (tmp_path / "fig2-runs.csv").read_bytes() == before


def test_reproduce_table1_tiny_puts_the_papers_numbers_beside_ours(tmp_path, capsys):
    assert main(["reproduce", "table1", *TINY, "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "solver (paper)" in printed and "103.22 s" in printed
    table = pd.read_csv(tmp_path / "table1.csv", keep_default_na=False)
    assert list(table["budget"]) == [2.0, 5.0]
    assert table.loc[0, "paper_solver"] == PAPER_TABLE1[2][0]
    assert float(table.loc[0, "paper_greedy_s"]) == PAPER_TABLE1[2][1]
    assert table.loc[1, "paper_solver"] == ""  # the paper has no D_max = 5
    assert list(table["solver_proven"]) == ["2/2", "2/2"]


def test_table1_gives_the_papers_figures_only_at_its_budgets():
    runs = pd.DataFrame(
        {
            "seed": [0, 0, 0, 0],
            "budget": [2.0, 2.0, 2.5, 2.5],
            "method": ["greedy", "exact", "greedy", "exact"],
            "score": [1.0, 2.0, 1.0, 2.0],
            "status": ["feasible", "optimal", "feasible", "optimal"],
            "gap": [None, 0.0, None, 0.0],
            "runtime_s": [0.1, 1.0, 0.1, 1.0],
        }
    )
    table = table1(runs)
    assert table.loc[0, "paper_solver"] == PAPER_TABLE1[2][0]
    assert table.loc[0, "paper_greedy_s"] == PAPER_TABLE1[2][1]
    assert table.loc[1, "paper_solver"] == ""  # 2.5 is not D_max = 2
    assert pd.isna(table.loc[1, "paper_greedy_s"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--topologies", "0"], "--topologies"),
        (["--time-limit", "-1"], "--time-limit"),
        (["--engine", "gurobi"], "unknown exact engine"),
    ],
)
def test_reproduce_bad_options(tmp_path, capsys, args, message):
    assert main(["reproduce", "fig2", *args, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "fig2-runs.csv").exists()


@pytest.mark.parametrize("budgets", ["2,-1", "nan", "2,inf", ","])
def test_reproduce_rejects_bad_budgets(capsys, budgets):
    with pytest.raises(SystemExit) as stopped:
        main(["reproduce", "fig2", "--budgets", budgets])
    assert stopped.value.code == 2
    assert "--budgets" in capsys.readouterr().err
