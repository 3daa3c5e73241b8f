"""The notebooks execute without error (tiny settings) and are stored without outputs."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
CODESIGN = Path(
    os.environ.get("CACHETRAJ_NOTEBOOK_SCENARIO", NOTEBOOKS.parent / "scenarios" / "codesign.toml")
)


@pytest.fixture(scope="module")
def kernel_name() -> str:
    """The ``python3`` kernel, installed for this interpreter if no spec is found."""
    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        KernelSpecManager().get_kernel_spec("python3")
    except NoSuchKernel:
        from ipykernel.kernelspec import install

        install(user=True)
    return "python3"


def _execute(name: str, kernel_name: str, tmp_path: Path, monkeypatch) -> nbformat.NotebookNode:
    monkeypatch.setenv("CACHETRAJ_NOTEBOOK_SIZE", "tiny")
    monkeypatch.setenv("CACHETRAJ_NOTEBOOK_OUT", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    client = nbclient.NotebookClient(
        notebook,
        kernel_name=kernel_name,
        timeout=600,
        resources={"metadata": {"path": str(NOTEBOOKS)}},
    )
    client.execute()
    return notebook


def _images(notebook) -> int:
    return sum(
        "image/png" in output.get("data", {})
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.outputs
    )


@pytest.mark.parametrize("name", ["cache_vs_budget.ipynb", "paper_reproduction.ipynb"])
def test_notebooks_are_stored_without_outputs(name):
    notebook = nbformat.read(NOTEBOOKS / name, as_version=4)
    nbformat.validate(notebook)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None


def test_paper_reproduction_notebook_runs(kernel_name, tmp_path, monkeypatch):
    notebook = _execute("paper_reproduction.ipynb", kernel_name, tmp_path, monkeypatch)
    assert (tmp_path / "paper-tiny" / "fig2-runs.csv").is_file()
    assert _images(notebook) >= 1


@pytest.mark.skipif(not CODESIGN.is_file(), reason="no co-design scenario bundled yet")
def test_cache_vs_budget_notebook_runs(kernel_name, tmp_path, monkeypatch):
    notebook = _execute("cache_vs_budget.ipynb", kernel_name, tmp_path, monkeypatch)
    assert (tmp_path / "cache-vs-budget-tiny.csv").is_file()
    assert _images(notebook) >= 4
