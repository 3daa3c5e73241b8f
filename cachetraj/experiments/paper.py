"""The paper's experiment (Section IV) as predefined sweeps: Fig. 2 and Table I.

Fig. 2: topologies of 50 nodes, ``D_max`` 2..16 min, the greedy (Algorithm 1) against the
exact optimum; means of collected score, run time, visited nodes and journey time. Table I: one
topology of 80 nodes, run times of the solver and the greedy per ``D_max``. The runs go
through the sweep machinery (executor + resumable store), so a reproduction that is stopped
resumes where it was.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cachetraj.experiments.sweep import Sweep

BUDGETS: tuple[int, ...] = (2, 4, 6, 8, 10, 12, 14, 16)

#: The paper's time cap on the solver (its footnote: stopped after 2 h).
PAPER_TIME_LIMIT = 7200.0

#: Table I of the paper (80 nodes, Gurobi): solver and greedy run time per D_max, as printed.
PAPER_TABLE1: dict[int, tuple[str, float]] = {
    2: ("103.22 s", 0.35),
    4: ("377.95 s", 0.27),
    6: ("> 2 h", 0.25),
    8: ("> 2 h", 0.25),
    10: ("> 2 h", 0.25),
    12: ("> 2 h", 0.39),
    14: ("> 2 h", 0.31),
    16: ("41 s", 0.31),
}


def paper_sweep(
    name: str,
    *,
    n: int,
    topologies: int,
    budgets: Sequence[float] = BUDGETS,
    time_limit: float | None = PAPER_TIME_LIMIT,
    engine: str | None = None,
    greedy: str = "greedy",
    generator: dict[str, Any] | None = None,
) -> Sweep:
    """The sweep of the paper's experiment: topologies x budgets x (greedy, exact).

    Parameters
    ----------
    name
        Label (``"fig2"``, ``"table1"``).
    n
        Locations per topology besides the depot.
    topologies
        Number of topologies; topology ``k`` is :func:`cachetraj.generate.paper_instance`
        with ``seed=k``.
    budgets
        ``D_max`` values in minutes.
    time_limit
        Seconds per solve (``None``: no limit).
    engine
        Exact engine (default: the exact method's default).
    greedy
        The heuristic to compare: ``greedy`` (the pseudo-code) or ``greedy-added`` (the text).
    generator
        Further :func:`~cachetraj.generate.paper_instance` arguments.
    """
    if topologies < 1:
        raise ValueError("need at least one topology")
    grid: dict[str, list[Any]] = {
        "seed": list(range(topologies)),
        "budget": [float(b) for b in budgets],
        "method": [greedy, "exact"],
    }
    if time_limit is not None:
        grid["time_limit"] = [float(time_limit)]
    if engine is not None:
        grid["engine"] = [engine]
    base = {"generator": {"n": n, **(generator or {})}, "caching": None, "base_dir": "."}
    return Sweep(base=base, grid=grid, name=name)


def pair_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """One row per (topology, budget): the heuristic's and the exact solve's figures side by side.

    ``gap`` is ``(exact - heuristic) / exact`` of the scores: the heuristic's gap to the
    optimum where the exact solve proved it (``proven``), else to the best tour it found.
    """
    exact = runs[runs["method"] == "exact"]
    other = runs[runs["method"] != "exact"]
    paired = other.merge(exact, on=["seed", "budget"], suffixes=("", "_exact"))
    scale = paired["score_exact"].where(paired["score_exact"] > 0, np.nan)
    paired["gap"] = ((paired["score_exact"] - paired["score"]) / scale).fillna(0.0)
    paired["proven"] = paired["status_exact"] == "optimal"
    return paired


def fig2_summary(runs: pd.DataFrame) -> pd.DataFrame:
    """Per ``D_max``: means of both methods, the greedy's gap, and how many optima are proven."""
    means = runs.pivot_table(
        index="budget",
        columns="method",
        values=["score", "runtime_s", "visited", "length"],
        aggfunc="mean",
    )
    means.columns = [f"{value}_{method}" for value, method in means.columns]
    paired = pair_runs(runs)
    gaps = paired.groupby("budget").agg(
        mean_gap_pct=("gap", lambda g: 100.0 * g.mean()),
        max_gap_pct=("gap", lambda g: 100.0 * g.max()),
        proven=("proven", "sum"),
        topologies=("proven", "size"),
    )
    return means.join(gaps).reset_index()


def table1(runs: pd.DataFrame) -> pd.DataFrame:
    """Table I: our solver's and greedy's run time per ``D_max`` beside the paper's.

    ``solver_gap_pct`` is the exact solve's own mean gap when it stopped (0 where proven);
    ``greedy_gap_pct`` the greedy's gap to the exact solve's score.
    """
    paired = pair_runs(runs)
    rows = []
    for budget, group in paired.groupby("budget"):
        printed = int(budget) if float(budget).is_integer() else None
        paper_solver, paper_greedy = PAPER_TABLE1.get(printed, ("", np.nan))
        proven = int(group["proven"].sum())
        rows.append(
            {
                "budget": budget,
                "solver_s": group["runtime_s_exact"].mean(),
                "solver_proven": f"{proven}/{len(group)}",
                "solver_gap_pct": 100.0 * group["gap_exact"].fillna(0.0).mean(),
                "greedy_s": group["runtime_s"].mean(),
                "greedy_gap_pct": 100.0 * group["gap"].mean(),
                "paper_solver": paper_solver,
                "paper_greedy_s": paper_greedy,
            }
        )
    return pd.DataFrame(rows)


def format_table1(table: pd.DataFrame) -> str:
    """Table I as text: one column per ``D_max``, ours beside the paper's."""
    header = ["D_max (min)", *(f"{b:g}" for b in table["budget"])]
    lines = [
        header,
        ["solver (ours)", *(f"{s:.3g} s" for s in table["solver_s"])],
        ["  proven", *table["solver_proven"]],
        ["  gap at stop", *(f"{g:.1f} %" for g in table["solver_gap_pct"])],
        ["solver (paper)", *table["paper_solver"]],
        ["greedy (ours)", *(f"{s * 1e3:.3g} ms" for s in table["greedy_s"])],
        ["greedy (paper)", *(_seconds(s) for s in table["paper_greedy_s"])],
        ["greedy gap", *(f"{g:.1f} %" for g in table["greedy_gap_pct"])],
    ]
    widths = [max(len(str(line[k])) for line in lines) for k in range(len(header))]
    return "\n".join(
        "  ".join(str(cell).rjust(width) for cell, width in zip(line, widths, strict=True))
        for line in lines
    )


def format_fig2(summary: pd.DataFrame, heuristic: str = "greedy") -> str:
    """The Fig. 2 summary as text: mean scores, the gap, and the proven count per ``D_max``."""
    columns = {
        "budget": "D_max",
        f"score_{heuristic}": f"score {heuristic}",
        "score_exact": "score exact",
        "mean_gap_pct": "mean gap %",
        "max_gap_pct": "max gap %",
        f"visited_{heuristic}": f"visited {heuristic}",
        "visited_exact": "visited exact",
        f"runtime_s_{heuristic}": f"time {heuristic} s",
        "runtime_s_exact": "time exact s",
    }
    view = summary[[c for c in columns if c in summary.columns]].rename(columns=columns)
    counts = zip(summary["proven"], summary["topologies"], strict=True)
    view["proven"] = [f"{proven}/{total}" for proven, total in counts]
    return view.to_string(index=False, float_format=lambda v: f"{v:.4g}")


def _seconds(value: float) -> str:
    return "" if np.isnan(value) else f"{value:g} s"


def write_outputs(
    kind: str, runs: pd.DataFrame, out_dir: Path
) -> tuple[pd.DataFrame, dict[str, Path]]:
    """Write the summary CSV (and the figure for ``fig2``).

    Returns the summary (:func:`fig2_summary` or :func:`table1`) and the paths written.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    if kind == "fig2":
        from cachetraj.plot import plot_paper_figure

        summary = fig2_summary(runs)
        summary_path = out_dir / "fig2-summary.csv"
        summary.to_csv(summary_path, index=False)
        figure_path = out_dir / "fig2.png"
        plot_paper_figure(runs).savefig(figure_path, dpi=120)
        return summary, {"summary": summary_path, "figure": figure_path}
    table = table1(runs)
    table_path = out_dir / "table1.csv"
    table.to_csv(table_path, index=False)
    return table, {"table": table_path}
