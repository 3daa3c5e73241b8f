"""The compiled search's helpers: its seeded generator and its guard against stale machine code."""

from __future__ import annotations

import numpy as np

from cachetraj.jit import _drop_stale_machine_code, integer, new_state, uniform


def test_generator_is_seeded_and_in_range():
    first, again, other = new_state(7), new_state(7), new_state(8)
    draws = [uniform(first) for _ in range(2000)]
    assert draws == [uniform(again) for _ in range(2000)]
    assert draws[:10] != [uniform(other) for _ in range(10)]
    assert min(draws) >= 0 and max(draws) < 1
    assert abs(np.mean(draws) - 0.5) < 0.03
    picks = {integer(first, 3, 6) for _ in range(500)}
    assert picks == {3, 4, 5}


def test_any_source_change_drops_all_cached_machine_code(tmp_path):
    # numba itself re-compiles a function only when its own file changes
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "moves.py").write_text("x = 1\n")
    (tmp_path / "search.py").write_text("y = 1\n")
    _drop_stale_machine_code(tmp_path)
    cache = tmp_path / "sub" / "__pycache__"
    cache.mkdir()
    compiled = [cache / "search._search-10.py311.nbi", cache / "search._search-10.py311.1.nbc"]
    for path in compiled:
        path.write_bytes(b"machine code")
    _drop_stale_machine_code(tmp_path)  # nothing changed: kept
    assert all(path.exists() for path in compiled)
    (tmp_path / "sub" / "moves.py").write_text("x = 2\n")  # a callee's file, not the caller's
    _drop_stale_machine_code(tmp_path)
    assert not any(path.exists() for path in compiled)
    assert (tmp_path / "__pycache__" / "numba-sources.sha256").exists()
