"""The records a map estimate hands on (ib_addon.correspondence.estimate) and their report form."""

import json

import numpy as np

from ib_addon.correspondence import (
    AlignmentFigures,
    AutoChoice,
    GapFigures,
    IntrinsicOptions,
    MapOptions,
    MapQuality,
    PointMapFigures,
    ProxyFigures,
    estimate_map,
    map_for,
)
from ib_addon.correspondence.directions import DirectionChoice
from ib_addon.shape import Shape

from shapes import star


def test_the_report_form_holds_only_the_figures_that_were_measured():
    quality = MapQuality(mean_gap=0.001, max_gap=0.01, coverage=0.9, orientation=1.0, stretch=0.02,
                         alignment=AlignmentFigures("rigid", 1.0, 0.0005))
    report = quality.as_dict()
    assert report == {"mean_gap": 0.001, "max_gap": 0.01, "coverage": 0.9, "orientation": 1.0, "stretch": 0.02,
                      "alignment": {"type": "rigid", "scale": 1.0, "residual": 0.0005}}
    assert json.loads(json.dumps(report)) == report  # plain JSON values
    assert MapQuality().as_dict() == {}


def test_nested_records_read_as_the_report_reads_them():
    inner = MapQuality.of(PointMapFigures(0.8, 0.99, 0.05), automatic_landmarks=6,
                          direction=DirectionChoice("reverse", {"forward": 0.2, "reverse": 0.1}))
    quality = MapQuality.of(PointMapFigures(0.7, 0.98, 0.06), automatic_landmarks=inner.found_landmarks,
                            proxy=ProxyFigures((600, 610), inner), direction=inner.direction,
                            candidates={"preserving": PointMapFigures(0.5, 0.9, 0.1)})
    report = quality.as_dict()
    assert report["proxy"] == {"vertices": [600, 610], "coverage": 0.8, "orientation": 0.99, "stretch": 0.05,
                               "automatic_landmarks": 6, "direction": {"chosen": "reverse",
                                                                        "distortion": {"forward": 0.2, "reverse": 0.1}}}
    assert report["candidates"] == {"preserving": {"coverage": 0.5, "orientation": 0.9, "stretch": 0.1}}
    assert quality.reversed and quality.found_landmarks == 6
    assert not MapQuality().reversed and MapQuality().found_landmarks == 0


def test_the_automatic_choice_reads_as_its_reason_alone_or_with_its_figures():
    assert AutoChoice("same topology").as_dict() == "same topology"
    apart = AutoChoice("surfaces apart", GapFigures(0.2, 0.5), placed=GapFigures(sampled_mean_gap=0.04))
    assert apart.as_dict() == {"reason": "surfaces apart", "mean_gap": 0.2, "max_gap": 0.5,
                               "placed": {"sampled_mean_gap": 0.04}}
    turned = AutoChoice("surfaces overlap at unit area about their centroids", GapFigures(0.0001, 0.001),
                        rotation=((1, 0, 0), (0, 0, -1), (0, 1, 0)), as_placed=GapFigures(0.3, 0.6))
    assert turned.as_dict()["rotation"] == [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    assert turned.as_dict()["as_placed"] == {"mean_gap": 0.3, "max_gap": 0.6}


def test_one_options_record_asks_for_the_same_map_as_the_arguments():
    vertices, faces = star()
    curled, _ = star(bend=0.1)
    source, target = Shape(vertices, faces), Shape(curled, faces)
    intrinsic = IntrinsicOptions(automatic_landmarks="off", both_directions="off")
    pairs = np.array([[0, 0], [100, 100], [200, 200]])
    by_record = map_for(source, target, 20, 20, MapOptions("intrinsic", landmarks=pairs, intrinsic=intrinsic))
    by_arguments = estimate_map(source, target, 20, 20, "intrinsic", landmarks=pairs, options=intrinsic)
    assert by_record.mode == "intrinsic" and by_record.quality.landmarks == 3
    assert np.array_equal(by_record.p2p, by_arguments.p2p)
    assert by_record.quality.as_dict() == by_arguments.quality.as_dict()
