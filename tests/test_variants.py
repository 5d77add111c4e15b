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
    """Walking against the same subject at rest: the far ends of the limbs move by a tenth of the height or more,
    the trunk by about a hundredth (the body is 1.67 tall)."""
    body = mh.load_body()
    posed = subject_variant(body, seed=0, pose="walking")
    assert posed.shape == body.vertices.shape and np.all(np.isfinite(posed))
    moved = np.linalg.norm(posed - subject_variant(body, seed=0), axis=1)
    names, labels, _ = mh.body_part_segments(body)
    median = {name: float(np.median(moved[labels == j])) for j, name in enumerate(names)}
    for part in ("forearm", "hand", "shin", "foot"):
        assert min(median[f"{part}.L"], median[f"{part}.R"]) > 0.15, (part, median)
    for part in ("neck", "abdomen", "pelvis"):
        assert median[part] < 0.02, (part, median)


def test_z_up_conversion():
    assert np.allclose(y_up_to_z_up(np.array([[1.0, 2.0, 3.0]])), [[1.0, -3.0, 2.0]])
