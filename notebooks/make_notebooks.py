"""Write the notebooks of this folder from the cells below (outputs cleared).

    python notebooks/make_notebooks.py

The notebooks only call the package's API; edit the cells here, not the .ipynb files. Each
notebook has a parameters cell: ``CACHETRAJ_NOTEBOOK_SIZE`` = ``tiny`` (the test suite),
``quick`` (default, a few minutes) or ``full``, and ``CACHETRAJ_NOTEBOOK_OUT`` the folder for
results (default ``output`` beside the notebook).
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

FIND_ROOT = """\
def find_root(start: Path) -> Path:
    \"\"\"The repository folder holding ``scenarios/`` (searched upwards from here).\"\"\"
    for folder in (start, *start.parents):
        if (folder / "scenarios").is_dir():
            return folder
    raise FileNotFoundError("run this notebook inside the cachetraj repository")


ROOT = find_root(Path.cwd())"""

CACHE_VS_BUDGET = [
    new_markdown_cell(
        """\
# How much cache, how much flight time?

For the bundled co-design scenario (`scenarios/codesign.toml`) this notebook sweeps the cache
capacity and the flight budget, solving tour and cache jointly at every cell, and shows

1. the collected reward over capacity × budget (heatmap),
2. the co-design gain over the baseline an analyst would use without it (cache the globally
   most popular files, then plan the tour),
3. where one more unit of cache is worth more than more flight time (marginal values), and
4. tour maps with the cached files for a few cells.

Every step is a call into `cachetraj`; the sweep is resumable, so re-running the notebook only
solves the cells that are missing from its results file."""
    ),
    new_code_cell(
        """\
import os
from pathlib import Path

from matplotlib.figure import Figure

from cachetraj.experiments import (
    marginal_values,
    method_gain,
    result_from_row,
    run_sweep,
    sweep_from_dict,
)
from cachetraj.io import load_scenario
from cachetraj.plot import plot_heatmap, plot_tour

%matplotlib inline"""
    ),
    new_code_cell(FIND_ROOT),
    new_markdown_cell("## Parameters"),
    new_code_cell(
        """\
SIZE = os.environ.get("CACHETRAJ_NOTEBOOK_SIZE", "quick")  # "tiny", "quick" or "full"
OUT = Path(os.environ.get("CACHETRAJ_NOTEBOOK_OUT", "output"))
SCENARIO = Path(os.environ.get("CACHETRAJ_NOTEBOOK_SCENARIO", ROOT / "scenarios" / "codesign.toml"))
CODESIGN = "exact"  # the joint optimum (fast on this scenario); "alternating" is the heuristic
BASELINE = "most-popular"
# capacities as fractions of the catalogue's total size; budgets as multiples of the scenario's
CAPACITY_FRACTIONS = {
    "tiny": [0.1, 0.3],
    "quick": [0.05, 0.1, 0.2, 0.3, 0.5],
    "full": [0.025, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5],
}[SIZE]
BUDGET_FACTORS = {
    "tiny": [0.5, 1.0],
    "quick": [0.25, 0.5, 0.75, 1.0, 1.5],
    "full": [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0],
}[SIZE]
WORKERS = os.cpu_count()"""
    ),
    new_markdown_cell("## The scenario"),
    new_code_cell(
        """\
scenario = load_scenario(SCENARIO)
instance, catalogue = scenario.instance, scenario.catalogue
print(f"{instance.name}: {instance.n} locations, budget {instance.budget:g} min")
print(
    f"{catalogue.n_files} files, total size {catalogue.total_size:g}, "
    f"capacity {catalogue.capacity:g}"
)
capacities = sorted({round(f * catalogue.total_size, 6) for f in CAPACITY_FRACTIONS})
budgets = sorted({round(f * instance.budget, 6) for f in BUDGET_FACTORS})
capacities, budgets"""
    ),
    new_markdown_cell(
        "## The sweep\n\nOne run per capacity × budget × method, appended to a CSV as it "
        "finishes (the same machinery as `cachetraj sweep`)."
    ),
    new_code_cell(
        """\
sweep = sweep_from_dict(
    {
        "name": "cache-vs-budget",
        "scenario": str(SCENARIO),
        "grid": {
            "capacity": capacities,
            "budget": budgets,
            "method": [CODESIGN, BASELINE],
        },
    },
    base_dir=SCENARIO.parent,
    source="cache_vs_budget notebook",
)
runs = run_sweep(sweep, OUT / f"cache-vs-budget-{SIZE}.csv", workers=WORKERS)
runs[["capacity", "budget", "method", "status", "score", "visited", "cache", "runtime_s"]]"""
    ),
    new_markdown_cell("## Collected reward over capacity × budget (co-design)"),
    new_code_cell(
        """\
codesign = runs[runs["method"] == CODESIGN]
ax = plot_heatmap(codesign, "capacity", "budget", "score")
ax.set_title(f"collected reward ({CODESIGN})")
ax.figure"""
    ),
    new_markdown_cell(
        "## Co-design gain over the most-popular baseline\n\n"
        "Percent more reward than caching the globally most popular files and then planning "
        "the tour."
    ),
    new_code_cell(
        """\
gain = method_gain(runs, ["capacity", "budget"], method=CODESIGN, baseline=BASELINE)
ax = plot_heatmap(gain, "capacity", "budget", "gain_pct", fmt=".1f", cmap="magma")
ax.set_title(f"gain of {CODESIGN} over {BASELINE} (%)")
best = gain.loc[gain["gain_pct"].idxmax()]
print(
    f"mean gain {gain['gain_pct'].mean():.1f} %, largest {best['gain_pct']:.1f} % "
    f"at capacity {best['capacity']:g}, budget {best['budget']:g} min"
)
ax.figure"""
    ),
    new_markdown_cell(
        """\
## Where is more cache worth more than more flight time?

At each cell, the elasticity of the reward to each resource: the percent more reward for one
percent more capacity, and for one percent more flight time (forward differences to the next
grid value). The map shows the ratio; above 1, growing the cache pays more than growing the
budget by the same fraction."""
    ),
    new_code_cell(
        """\
marginal = marginal_values(codesign, "capacity", "budget")
ratios = marginal.dropna(subset=["ratio"])
ax = plot_heatmap(ratios, "capacity", "budget", "ratio", fmt=".2f", cmap="coolwarm")
ax.set_title("elasticity to cache / elasticity to flight time")
print(marginal["better"].value_counts().to_string())
ax.figure"""
    ),
    new_code_cell(
        """\
marginal.pivot_table(index="budget", columns="capacity", values="better", aggfunc="first")"""
    ),
    new_markdown_cell(
        "## Tours and caches of a few cells\n\nThe smallest cache with the largest budget, "
        "the middle of the grid, and the largest cache with the smallest budget."
    ),
    new_code_cell(
        """\
cells = [
    (capacities[0], budgets[-1]),
    (capacities[len(capacities) // 2], budgets[len(budgets) // 2]),
    (capacities[-1], budgets[0]),
]
fig = Figure(figsize=(6 * len(cells), 6), layout="constrained")
for ax, (capacity, budget) in zip(fig.subplots(1, len(cells)), cells, strict=True):
    row = codesign[(codesign["capacity"] == capacity) & (codesign["budget"] == budget)].iloc[0]
    cell_instance, cell_catalogue = sweep.problem(row)
    plot_tour(cell_instance, result_from_row(row), ax=ax, catalogue=cell_catalogue)
    ax.set_title(f"capacity {capacity:g}, budget {budget:g} min: reward {row['score']:.3g}")
fig"""
    ),
]

PAPER_REPRODUCTION = [
    new_markdown_cell(
        """\
# The paper's Fig. 2: greedy against the optimum

Fountoulakis, Paschos, Pappas, *UAV Trajectory Optimization for Time Constrained
Applications*: random topologies (50 nodes, 70 km/h, depot at the origin), flight budget
`D_max` from 2 to 16 minutes, the greedy of Algorithm 1 against the exact optimum. The runs
come from the command line,

    cachetraj reproduce fig2 --topologies 100 --n 50 --time-limit 7200 --out reproduce

and this notebook reads the CSV it writes. The paper's full setting takes hours; the quick
setting below takes a few minutes."""
    ),
    new_code_cell(
        """\
import os
from pathlib import Path

from cachetraj.cli import main as cachetraj_cli
from cachetraj.experiments import fig2_summary, read_results
from cachetraj.experiments.paper import pair_runs
from cachetraj.plot import plot_paper_figure

%matplotlib inline"""
    ),
    new_markdown_cell("## Parameters"),
    new_code_cell(
        """\
SIZE = os.environ.get("CACHETRAJ_NOTEBOOK_SIZE", "quick")  # "tiny", "quick" or "full"
OUT = Path(os.environ.get("CACHETRAJ_NOTEBOOK_OUT", "output")) / f"paper-{SIZE}"
SETTINGS = {
    "tiny": {"topologies": 2, "n": 10, "budgets": "2,6,10", "time_limit": 20},
    "quick": {"topologies": 10, "n": 30, "budgets": "2,4,6,8,10,12,14,16", "time_limit": 30},
    "full": {"topologies": 100, "n": 50, "budgets": "2,4,6,8,10,12,14,16", "time_limit": 7200},
}[SIZE]
SETTINGS"""
    ),
    new_markdown_cell(
        "## Run (or resume) the reproduction\n\nThe same as the shell command above; a "
        "finished run is not repeated."
    ),
    new_code_cell(
        """\
status = cachetraj_cli(
    [
        "reproduce",
        "fig2",
        "--topologies",
        str(SETTINGS["topologies"]),
        "--n",
        str(SETTINGS["n"]),
        "--budgets",
        SETTINGS["budgets"],
        "--time-limit",
        str(SETTINGS["time_limit"]),
        "--out",
        str(OUT),
        "--quiet",
    ]
)
assert status == 0"""
    ),
    new_markdown_cell("## The runs, one row per topology, budget and method"),
    new_code_cell(
        """\
runs = read_results(OUT / "fig2-runs.csv")
runs[["seed", "budget", "method", "status", "score", "visited", "length", "runtime_s"]].head(10)"""
    ),
    new_markdown_cell(
        "## The four panels\n\nMeans over the topologies with one standard deviation: "
        "collected score, run time (log scale), visited nodes (depot included) and journey time."
    ),
    new_code_cell("plot_paper_figure(runs)"),
    new_markdown_cell(
        "## How close is the greedy to the optimum?\n\nPer `D_max`: the greedy's mean and "
        "worst gap to the exact solve's score, and how many exact solves proved optimality "
        "within the time limit (an unproven one is compared with its best tour)."
    ),
    new_code_cell(
        """\
summary = fig2_summary(runs)
summary[["budget", "score_greedy", "score_exact", "mean_gap_pct", "max_gap_pct", "proven"]]"""
    ),
    new_code_cell(
        """\
paired = pair_runs(runs)
print(
    f"greedy: mean gap {100 * paired['gap'].mean():.1f} %, worst {100 * paired['gap'].max():.1f} %"
    f" over {len(paired)} solves; exact proven optimal in {int(paired['proven'].sum())}"
)
worst = summary.loc[summary["mean_gap_pct"].idxmax()]
print(f"largest mean gap at D_max = {worst['budget']:g} min: {worst['mean_gap_pct']:.1f} %")"""
    ),
]


def write(name: str, cells: list) -> Path:
    """Write one notebook with a Python 3 kernel and no outputs."""
    notebook = new_notebook(
        cells=cells,
        metadata={
            "kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"},
            "language_info": {"name": "python"},
        },
    )
    path = HERE / name
    nbformat.validate(notebook)
    nbformat.write(notebook, path)
    return path


if __name__ == "__main__":
    for name, cells in (
        ("cache_vs_budget.ipynb", CACHE_VS_BUDGET),
        ("paper_reproduction.ipynb", PAPER_REPRODUCTION),
    ):
        print(f"wrote {write(name, cells)}")
