"""The demo's pieces that run without a long computation: targets, report, Data Transfer baseline."""

import numpy as np
import trimesh

from ib_addon import Settings
from bench.blender_baseline import data_transfer
from bench.demo import report_markdown


def test_data_transfer_copies_weights_between_coincident_meshes():
    sphere = trimesh.creation.icosphere(subdivisions=2)
    weights = {"top": (sphere.vertices[:, 2] > 0).astype(float), "half": np.full(len(sphere.vertices), 0.5)}
    moved = data_transfer(sphere.vertices, sphere.faces, weights, sphere.vertices, sphere.faces)
    assert moved.shape == (len(sphere.vertices), 2)
    assert np.allclose(moved[:, 0], weights["top"]) and np.allclose(moved[:, 1], 0.5)


def test_report_lists_every_target():
    rows = [
        {"target": "posed", "vertices": 10, "ours": 0.97, "ours_ib": 0.95, "data_transfer": 0.8, "map": "intrinsic", "seconds": 3.0},
        {"target": "remeshed", "vertices": 8, "ours": 0.9, "ours_ib": 0.85, "data_transfer": 0.6, "map": "intrinsic", "seconds": 4.0},
    ]
    text = report_markdown(rows, Settings(), "intrinsic", True)
    assert "| posed | 10 | 0.970 | 0.950 | 0.800 |" in text and "| remeshed | 8 | 0.900 | 0.850 | 0.600 |" in text
    assert "output rule `hybrid`" in text
    assert "5 landmark pairs" in text
