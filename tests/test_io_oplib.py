"""The OPLib reader on small hand-written files: formats, conventions and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import InputError, check
from cachetraj.io import read_instance, read_oplib, read_oplib_tour

# Four nodes on a 3-4-5 rectangle: EUC_2D distances 3, 4 and 5.
EUC = """NAME : rect
COMMENT : a test
TYPE : OP
DIMENSION : 4
COST_LIMIT : 14
EDGE_WEIGHT_TYPE: EUC_2D
NODE_COORD_SECTION
1 0 0
2 3 0
3 3 4
4 0 4
NODE_SCORE_SECTION
1 7
2 1
3 2
4 3
DEPOT_SECTION
 1
 -1
EOF
"""

# The same distances as an explicit matrix: 3 (1-2), 5 (1-3), 4 (1-4), 4 (2-3), 5 (2-4), 3 (3-4).
MATRICES = {
    "LOWER_DIAG_ROW": "0 3 0\n 5 4 0 4 5\n 3 0",
    "UPPER_ROW": "3 5 4 4\n5\n3",
    "FULL_MATRIX": "0 3 5 4\n3 0 4 5\n5 4 0 3\n4 5 3 0",
    "LOWER_ROW": "3 5 4 4 5 3",
    "UPPER_DIAG_ROW": "0 3 5 4 0 4 5 0 3 0",
}


def explicit(form: str, weights: str) -> str:
    return (
        "NAME: rect\nTYPE: OP\nDIMENSION: 4\nCOST_LIMIT: 14\nEDGE_WEIGHT_TYPE: EXPLICIT\n"
        f"EDGE_WEIGHT_FORMAT: {form} \nEDGE_WEIGHT_SECTION\n{weights}\n"
        "NODE_SCORE_SECTION\n1 7\n2 1\n3 2\n4 3\nDEPOT_SECTION\n1\n-1\nEOF\n"
    )


def write(tmp_path, text: str, name: str = "x.oplib"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_coordinates_file(tmp_path):
    instance = read_oplib(write(tmp_path, EUC))
    assert instance.ids == (1, 2, 3, 4)
    assert instance.name == "rect"
    assert instance.budget == 14.0
    assert instance.closed and instance.ids[instance.start] == 1
    assert instance.times[0].tolist() == [0, 3, 5, 4]
    assert instance.coords.tolist() == [[0, 0], [3, 0], [3, 4], [0, 4]]
    # The depot's score counts: 7 + 1 + 2 + 3 around the whole rectangle (length 14).
    assert check(instance, [1, 2, 3, 4, 1]).score == 13.0
    assert read_instance(write(tmp_path, EUC)).n == 4


@pytest.mark.parametrize("form", sorted(MATRICES))
def test_explicit_formats(tmp_path, form):
    instance = read_oplib(write(tmp_path, explicit(form, MATRICES[form])))
    expected = read_oplib(write(tmp_path, EUC, "euc.oplib")).times
    np.testing.assert_array_equal(instance.times, expected)
    assert instance.coords is None


def test_explicit_with_display_coordinates(tmp_path):
    display = "DISPLAY_DATA_SECTION\n1 0 0\n2 3 0\n3 3 4\n4 0 4\n"
    text = explicit("UPPER_ROW", MATRICES["UPPER_ROW"]).replace(
        "NODE_SCORE", display + "NODE_SCORE"
    )
    instance = read_oplib(write(tmp_path, text))
    assert instance.coords.tolist() == [[0, 0], [3, 0], [3, 4], [0, 4]]
    assert instance.metric.kind == "explicit"


def test_sections_in_any_order_and_rounding(tmp_path):
    text = EUC.replace("2 3 0", "2 3.4 0.2").replace("NAME : rect\n", "")
    score_block = "NODE_SCORE_SECTION\n1 7\n2 1\n3 2\n4 3\n"
    text = text.replace(score_block, "").replace(
        "NODE_COORD_SECTION", score_block + "NODE_COORD_SECTION"
    )
    instance = read_oplib(write(tmp_path, text, "named-by-file.oplib"))
    assert instance.name == "named-by-file"
    assert instance.times[0, 1] == 3.0  # nint(3.406)
    assert instance.scores.tolist() == [7, 1, 2, 3]


def test_solution_tour(tmp_path):
    sol = write(
        tmp_path,
        "NAME : rect\nROUTE_COST : 14\nNODE_SEQUENCE_SECTION\n1\n2\n3\n4\n-1\n"
        "DEPOT_SECTION\n1\n-1\nEOF\n",
        "x.sol",
    )
    assert read_oplib_tour(sol) == [1, 2, 3, 4, 1]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (
            lambda t: t.replace("NODE_SCORE_SECTION\n1 7\n2 1\n3 2\n4 3\n", ""),
            "missing NODE_SCORE_SECTION",
        ),
        (lambda t: t.replace("DEPOT_SECTION\n 1\n -1\n", ""), "missing DEPOT_SECTION"),
        (lambda t: t.replace(" 1\n -1", " -1"), "names no depot"),
        (lambda t: t.replace(" 1\n -1", " 1\n 2\n -1"), "2 depots"),
        (lambda t: t.replace(" 1\n -1", " 9\n -1"), "outside 1..4"),
        (lambda t: t.replace(" 1\n -1", " 1\n"), "does not end with -1"),
        (lambda t: t.replace("COST_LIMIT : 14\n", ""), "missing COST_LIMIT"),
        (
            lambda t: t.replace("COST_LIMIT : 14", "COST_LIMIT : lots"),
            "COST_LIMIT: 'lots' is not a number",
        ),
        (
            lambda t: t.replace("DIMENSION : 4", "DIMENSION : 5"),
            "has 4 of 5 nodes (node 5 missing)",
        ),
        (lambda t: t.replace("DIMENSION : 4", "DIMENSION : 2.5"), "positive integer"),
        (lambda t: t.replace("EUC_2D", "MAN_2D"), "EDGE_WEIGHT_TYPE 'MAN_2D' is not supported"),
        (lambda t: t.replace("TYPE : OP", "TYPE : TSP"), "TYPE is 'TSP', not OP"),
        (lambda t: t.replace("3 3 4", "3 3 four"), "'four' is not a number"),
        (lambda t: t.replace("3 3 4", "3 3"), "expected 3 values, got 2"),
        (lambda t: t.replace("3 3 4", "2 3 4"), "node 2 appears twice"),
        (lambda t: t.replace("4 0 4", "X4 0 4"), "unknown keyword"),
        (lambda t: t.replace("2 1\n", "2 -1\n"), "negative score"),
        (lambda t: t.replace("2 1\n", "2 nan\n"), "not a finite number"),
        (lambda t: "1 2 3\n" + t, "data outside a section"),
    ],
)
def test_malformed_files(tmp_path, edit, message):
    path = write(tmp_path, edit(EUC))
    with pytest.raises(InputError, match="^" + str(path).replace("\\", "\\\\")) as error:
        read_oplib(path)
    assert message in str(error.value)


@pytest.mark.parametrize(
    ("form", "weights", "message"),
    [
        (
            "LOWER_DIAG_ROW",
            "0 3 0 5 4 0 4 5 3",
            "has 9 numbers; LOWER_DIAG_ROW for DIMENSION 4 needs 10",
        ),
        ("UPPER_ROW", "3 5 4 4 5 x", "'x' is not a number"),
        ("UPPER_ROW", "3 5 4 4 5 -3", "negative weight"),
        ("SPIRAL", "3 5 4 4 5 3", "EDGE_WEIGHT_FORMAT 'SPIRAL' is not supported"),
    ],
)
def test_malformed_matrices(tmp_path, form, weights, message):
    with pytest.raises(InputError, match=message):
        read_oplib(write(tmp_path, explicit(form, weights)))


def test_missing_and_unknown_files(tmp_path):
    with pytest.raises(InputError, match="nothere.oplib: file not found"):
        read_oplib(tmp_path / "nothere.oplib")
    with pytest.raises(InputError, match="unknown file type '.dat'"):
        read_instance(tmp_path / "x.dat")
    binary = tmp_path / "bin.oplib"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InputError, match="not a UTF-8 text file"):
        read_oplib(binary)


FORMATS = [
    "FULL_MATRIX",
    *(
        f"{part}_{order}"
        for part in ("UPPER", "LOWER", "UPPER_DIAG", "LOWER_DIAG")
        for order in ("ROW", "COL")
    ),
]


def _listed(matrix: np.ndarray, form: str) -> list[int]:
    """The numbers of a matrix in the order TSPLIB's definition of the format lists them."""
    n = len(matrix)
    if form == "FULL_MATRIX":
        return matrix.ravel().tolist()
    part, _, order = form.rpartition("_")

    def keep(i: int, j: int) -> bool:
        return (i < j if part.startswith("UPPER") else i > j) or ("DIAG" in part and i == j)

    cells = [(i, j) if order == "ROW" else (j, i) for i in range(n) for j in range(n)]
    return [int(matrix[i, j]) for i, j in cells if keep(i, j)]


@pytest.mark.parametrize("form", FORMATS)
@settings(max_examples=10, deadline=None)
@given(n=st.integers(1, 7), data=st.data())
def test_explicit_round_trip(tmp_path_factory, form, n, data):
    upper = np.triu(
        np.array(data.draw(st.lists(st.integers(0, 999), min_size=n * n, max_size=n * n))).reshape(
            n, n
        ),
        1,
    )
    matrix = upper + upper.T
    values = _listed(matrix, form)
    # Wrap the numbers over lines at random places, as files do.
    breaks = data.draw(st.lists(st.booleans(), min_size=len(values), max_size=len(values)))
    weights = "".join(f"{v}{chr(10) if b else ' '}" for v, b in zip(values, breaks, strict=True))
    scores = "".join(f"{k} {k % 3}\n" for k in range(1, n + 1))
    text = (
        f"NAME: r\nTYPE: OP\nDIMENSION: {n}\nCOST_LIMIT: 10\nEDGE_WEIGHT_TYPE: EXPLICIT\n"
        f"EDGE_WEIGHT_FORMAT: {form}\nEDGE_WEIGHT_SECTION\n{weights}\n"
        f"NODE_SCORE_SECTION\n{scores}DEPOT_SECTION\n1\n-1\nEOF\n"
    )
    path = write(tmp_path_factory.mktemp("oplib"), text)
    np.testing.assert_array_equal(read_oplib(path).times, matrix)
