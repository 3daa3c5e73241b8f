"""The README's Python snippets run, in order, as one script (in a scratch folder that sees
the repository's ``scenarios/``)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def snippets() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_readme_python_snippets_run(monkeypatch, capsys, tmp_path):
    # in a folder of its own, so that files the snippets write (a mission, a plot) land there
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    blocks = snippets()
    assert len(blocks) >= 3
    namespace: dict = {"__name__": "readme"}
    for k, block in enumerate(blocks):
        exec(compile(block, f"README.md python block {k + 1}", "exec"), namespace)
    assert "optimal" in capsys.readouterr().out
