import re

import numpy as np

from bench import pieces
from ib_addon import Shape
from ib_addon.spectrum import SMALL_PIECE_SHARE


def small_piece_count(figure) -> int:
    """Connected pieces with less than ``SMALL_PIECE_SHARE`` of the area: each gets one piece atom."""
    shape = Shape(figure.vertices, figure.faces)
    area = shape.pieces.areas(shape.mass)
    return int(np.count_nonzero(area < SMALL_PIECE_SHARE * area.sum()))


def test_pieces_bench_codes_and_moves_the_base_mesh_with_its_helpers(capsys):
    assert pieces.main(["--quick", "--rules", "ib"]) == 0
    out = capsys.readouterr().out
    whole = re.search(r"whole base mesh: 19158 vertices, (\d+) piece atoms; .* over 19 part groups ([\d.]+)", out)
    assert whole and int(whole.group(1)) == small_piece_count(pieces.character(None)) > 100
    assert float(whole.group(2)) < 0.1  # all 100 eigenvalues were the pieces' constants: 0.99 before
    labels = [float(x) for x in re.findall(r"rule ib: part labels ([\d.]+)", out)]
    assert len(labels) == 2 and min(labels) > 0.9
