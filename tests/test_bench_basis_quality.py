"""The quality-bar command's measurement on a small mesh."""

import numpy as np

from ib_addon import Shape
from bench import basis_quality


def test_rows_measure_both_bases_and_the_bar_reads_them(bumpy):
    shape = Shape(*bumpy)
    rows = basis_quality.evaluate(shape, shape, np.arange(shape.vertex_count), dims=(6, 12), regions=4)
    assert [r["k"] for r in rows] == [6, 12]
    for r in rows:
        for name in ("std", "ours", "ours (8)"):  # the same shape: the transfer is the approximation
            assert np.isclose(r[f"{name} transfer"], r[f"{name} approx"])
    assert rows[1]["std approx"] < rows[0]["std approx"]
    worse = [dict(r, **{"ours transfer": r["std transfer"] + 1}) for r in rows]
    assert not basis_quality.passes(worse)
    better = [dict(r, **{"ours approx": 0.0, "ours transfer": 0.0}) for r in rows]
    assert basis_quality.passes(better)
    assert "| 6 |" in basis_quality.markdown(rows)
