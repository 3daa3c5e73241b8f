"""The KU Leuven reader on small hand-written files: format details and bad input."""

from __future__ import annotations

import math

import pytest

from cachetraj import InputError, check
from cachetraj.io import read_instance, read_kul

# Start (0,0), end (3,0), and two optional points; CRLF, tabs, trailing zeros, no final newline.
TEXT = "7.5\t1\r\n0\t0\t0\r\n3.00\t0\t0\r\n0\t4\t10\r\n1.5\t1\t2"


def write(tmp_path, text: str):
    path = tmp_path / "op.txt"
    path.write_bytes(text.encode())
    return path


def test_format(tmp_path):
    instance = read_kul(write(tmp_path, TEXT))
    assert instance.ids == (1, 2, 3, 4)
    assert (instance.start, instance.end) == (0, 1)
    assert instance.budget == 7.5
    assert instance.scores.tolist() == [0, 0, 10, 2]
    assert instance.name == "op"
    # Unrounded Euclidean lengths.
    assert check(instance, [1, 4, 2]).length == pytest.approx(2 * math.sqrt(1.5**2 + 1))
    assert check(instance, [1, 4, 2]).score == 2.0
    assert read_instance(write(tmp_path, TEXT.replace("\r\n", "\n") + "\n\n")).n == 4


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty file"),
        ("7.5\r\n0 0 0\r\n1 0 0", "line 1: expected 'Tmax P' (2 values), got 1"),
        ("7.5 2\r\n0 0 0\r\n1 0 0", "P = 2 paths"),
        ("long 1\r\n0 0 0\r\n1 0 0", "line 1: Tmax: 'long' is not a number"),
        ("-1 1\r\n0 0 0\r\n1 0 0", "budget: must be a non-negative number"),
        ("7.5 1\r\n0 0 0", "1 points"),
        ("7.5 1\r\n0 0 0\r\n1 0\r\n", "line 3: expected 'x y score' (3 values), got 2"),
        ("7.5 1\r\n0 0 0\r\n1 0 ten\r\n", "line 3: 'ten' is not a number"),
        ("7.5 1\r\n0 0 0\r\n1 0 -2\r\n", "negative score"),
    ],
)
def test_malformed_files(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(InputError, match="^" + str(path).replace("\\", "\\\\")) as error:
        read_kul(path)
    assert message in str(error.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        read_kul(tmp_path / "none.txt")
