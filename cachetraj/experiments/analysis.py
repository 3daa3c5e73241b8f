"""Reading sweep results: results back from rows, method gains, marginal values of resources."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from cachetraj.result import Result


def result_from_row(row: Mapping[str, Any] | pd.Series) -> Result:
    """The :class:`Result` a results row records (:meth:`Result.from_row`)."""
    return Result.from_row(row)


def method_gain(
    frame: pd.DataFrame,
    by: Sequence[str],
    *,
    method: str,
    baseline: str,
    value: str = "score",
) -> pd.DataFrame:
    """Gain of ``method`` over ``baseline`` in each group of ``by`` (means over the rest).

    Returns one row per group with the two means, ``gain`` (the difference) and
    ``gain_pct`` (relative to the baseline; 0 where both are 0).
    """
    by = list(by)
    means = frame.pivot_table(index=by, columns="method", values=value, aggfunc="mean")
    for name in (method, baseline):
        if name not in means.columns:
            raise KeyError(f"no rows of method {name!r}")
    table = pd.DataFrame({method: means[method], baseline: means[baseline]})
    table["gain"] = table[method] - table[baseline]
    scale = table[baseline].where(table[baseline] > 0, np.nan)
    table["gain_pct"] = (100.0 * table["gain"] / scale).fillna(0.0)
    return table.reset_index()


def marginal_values(frame: pd.DataFrame, x: str, y: str, value: str = "score") -> pd.DataFrame:
    """Marginal value of the two resources ``x`` and ``y`` at each grid cell.

    The mean of ``value`` over each ``(x, y)`` cell gives a grid ``R``; at every cell with a
    next value along an axis this returns the forward difference per unit (``d<value>_d<x>``)
    and the elasticity ``(dR / R) / (dx / x)``: the percent change of the value per percent
    more of the resource, which compares resources of different units (e.g. cache size and
    flight minutes). ``better`` names the resource whose elasticity is larger there, and
    ``ratio`` is the elasticity to ``x`` over that to ``y`` (where the latter is positive).
    """
    grid = frame.pivot_table(index=y, columns=x, values=value, aggfunc="mean")
    grid = grid.sort_index().sort_index(axis=1)
    xs, ys = grid.columns.to_numpy(dtype=float), grid.index.to_numpy(dtype=float)
    values = grid.to_numpy(dtype=float)
    rows = []
    for i, y_value in enumerate(ys):
        for j, x_value in enumerate(xs):
            here = values[i, j]
            row = {x: x_value, y: y_value, value: here}
            for axis, step in ((x, (0, 1)), (y, (1, 0))):
                ni, nj = i + step[0], j + step[1]
                per_unit = elasticity = np.nan
                if ni < len(ys) and nj < len(xs):
                    delta = (ys[ni] - y_value) if axis == y else (xs[nj] - x_value)
                    per_unit = (values[ni, nj] - here) / delta
                    level = y_value if axis == y else x_value
                    if here > 0 and level > 0:
                        elasticity = per_unit * level / here
                row[f"d{value}_d{axis}"] = per_unit
                row[f"elasticity_{axis}"] = elasticity
            ex, ey = row[f"elasticity_{x}"], row[f"elasticity_{y}"]
            row["better"] = None if np.isnan(ex) or np.isnan(ey) else (x if ex > ey else y)
            row["ratio"] = ex / ey if ey > 0 else np.nan
            rows.append(row)
    return pd.DataFrame(rows)
