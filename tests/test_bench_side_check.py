"""``python -m bench side_check`` on one pair of each kind: the figures it prints are the check's own."""

import numpy as np

from bench import makehuman, side_check
from bench.body_pairs import posed
from ib_addon.correspondence import symmetry
from ib_addon.shape import Shape


def test_the_torso_tells_the_true_map_from_its_mirror_image_on_a_random_pair():
    body = makehuman.load_body()
    mirror = side_check.twins(body)
    assert np.array_equal(mirror[mirror], np.arange(mirror.size))
    (a, b), = side_check.pair_list(1, 0)
    assert a == ("random", "8400") and b == ("random", "8401")
    figures = side_check.handedness_figures(posed(*a), Shape(posed(*b), body.faces), mirror)
    assert figures["whole_right"] < symmetry.PLACEMENT_MARGIN  # this pair's whole bodies say too little
    assert figures["torso_right"] > 0.05 and figures["torso_mirror"] < -0.05


def test_the_command_prints_the_summary_of_both_studies(capsys):
    assert side_check.main(["--random", "1", "--drawn", "1"]) == 0
    out = capsys.readouterr().out
    assert "torso: right maps with h < 0.004 0, mirror images with h > 0 0, of 2" in out
    assert "turned a quarter about up (0 of 1 with shared axes): right maps doubted 0, mirror images called whole 1" in out
