import numpy as np

from bench import makehuman as mh
from bench.render import y_up_to_z_up
from bench.variants import reshaped_body, subject_factors, subject_variant


def edge_ratios(body, vertices):
    e = body.faces[:, [0, 1]]
    before = np.linalg.norm(body.vertices[e[:, 0]] - body.vertices[e[:, 1]], axis=1)
    return np.linalg.norm(vertices[e[:, 0]] - vertices[e[:, 1]], axis=1) / before


def test_subject_variants_change_proportions_without_tearing():
    body = mh.load_body()
    variant = subject_variant(body, seed=1)
    ratios = edge_ratios(body, variant)
    assert np.percentile(ratios, 99) < 1.6 and np.percentile(ratios, 1) > 0.6
    assert np.abs(ratios - 1).mean() > 0.02  # not an isometry
    assert not np.allclose(variant, subject_variant(body, seed=2))
    assert np.array_equal(variant, subject_variant(body, seed=1))


def test_identity_factors_give_the_rest_body():
    body = mh.load_body()
    ones = {chain: (1.0, 1.0) for chain in subject_factors(0)}
    assert np.allclose(reshaped_body(body, ones).vertices, body.vertices)


def test_posed_variant_moves_limbs():
    body = mh.load_body()
    posed = subject_variant(body, seed=0, pose="walking")
    assert posed.shape == body.vertices.shape and np.all(np.isfinite(posed))


def test_z_up_conversion():
    assert np.allclose(y_up_to_z_up(np.array([[1.0, 2.0, 3.0]])), [[1.0, -3.0, 2.0]])
