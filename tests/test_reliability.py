"""Malformed meshes and parameters against the core API, and property-based checks.

Each awkward mesh works: its groups are approximated, and moved onto a copy
of it whose vertices come in another order, so the map is estimated (the
automatic map finds the surfaces overlap: spatial) and both the paper's
rule (eq. 13, through C and the transferred basis) and the hybrid run. A
broken mesh fails with an InputError that says what is wrong; the same
input always gives bit-identical output.
"""

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings, strategies as st
from scipy.spatial import ConvexHull

from ib_addon import InputError, Settings, Shape, approximate_groups, relative_error, transfer_groups

SMALL = Settings(k=8, sample_ratio=0.2)

#: A transfer's relative error (eq. 14) against the moved group: an output of 0.5 everywhere scores 0.71 on a
#: half-space indicator and no output 1.0; the paper's rule scores 0.02–0.38 on these meshes at k = 8.
IB_ERROR = 0.45


def sane(result, vertex_count):
    assert result.weights.shape[0] == vertex_count
    assert np.all(np.isfinite(result.weights))
    assert result.weights.min() >= 0.0 and result.weights.max() <= 1.0


def reindexed(vertices, faces, seed=0):
    """The same surface with its vertices in a random order: target vertex i is source vertex ``order[i]``."""
    order = np.random.default_rng(seed).permutation(len(vertices))
    return vertices[order], np.argsort(order)[np.asarray(faces)], order


def transfer_error(truth, result, shape):
    return float(relative_error(truth[:, None], result.weights, shape.input_mass)[0])


def half(vertices):
    return {"half": (vertices[:, 0] > np.median(vertices[:, 0])).astype(float)}


def two_spheres():
    a = trimesh.creation.icosphere(subdivisions=2)
    b = trimesh.creation.icosphere(subdivisions=2)
    vertices = np.vstack([a.vertices, b.vertices + [3.0, 0.0, 0.0]])
    faces = np.vstack([a.faces, b.faces + len(a.vertices)])
    return vertices, faces


def non_manifold():
    """Three squares sharing one edge (a 'book' of pages)."""
    vertices = np.array(
        [[0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1], [-1, 0, 0], [-1, 0, 1], [0, 1, 0], [0, 1, 1]], dtype=float
    )
    sub = trimesh.Trimesh(vertices, [[0, 2, 3], [0, 3, 1], [0, 1, 5], [0, 5, 4], [0, 6, 7], [0, 7, 1]], process=False)
    sub = sub.subdivide().subdivide()
    return np.asarray(sub.vertices), np.asarray(sub.faces)


def flipped_faces():
    mesh = trimesh.creation.icosphere(subdivisions=2)
    faces = np.asarray(mesh.faces).copy()
    faces[::3] = faces[::3, ::-1]
    return np.asarray(mesh.vertices), faces


def duplicated_vertices():
    mesh = trimesh.creation.icosphere(subdivisions=2)
    vertices = np.vstack([mesh.vertices, mesh.vertices[:10]])
    faces = np.asarray(mesh.faces).copy()
    n = len(mesh.vertices)
    faces[:20] = np.where(faces[:20] < 10, faces[:20] + n, faces[:20])
    return vertices, faces


def loose_vertices():
    mesh = trimesh.creation.icosphere(subdivisions=2)
    return np.vstack([mesh.vertices, np.random.default_rng(0).random((7, 3)) * 5]), np.asarray(mesh.faces)


def open_surface():
    grid = trimesh.creation.box().subdivide().subdivide()
    keep = grid.triangles_center[:, 2] < 0.49  # remove the lid: a boundary appears
    return np.asarray(grid.vertices), np.asarray(grid.faces)[keep]


WORKING = {
    "several components": two_spheres,
    "non-manifold edges": non_manifold,
    "inconsistently oriented faces": flipped_faces,
    "duplicated vertices": duplicated_vertices,
    "loose vertices": loose_vertices,
    "open surface with boundary": open_surface,
    "huge scale": lambda: (trimesh.creation.icosphere(2).vertices * 1e6, trimesh.creation.icosphere(2).faces),
    "tiny scale": lambda: (trimesh.creation.icosphere(2).vertices * 1e-6, trimesh.creation.icosphere(2).faces),
}


@pytest.mark.parametrize("case", sorted(WORKING))
def test_awkward_meshes_work(case):
    vertices, faces = (np.asarray(a) for a in WORKING[case]())
    groups = half(vertices)
    shape = Shape(vertices, faces)
    result = approximate_groups(shape, groups, SMALL)
    sane(result, len(vertices))
    assert result.report["groups"]["half"]["approximation_error"] < IB_ERROR
    assert transfer_error(groups["half"], result, shape) < IB_ERROR
    target_vertices, target_faces, order = reindexed(vertices, faces)
    target = Shape(target_vertices, target_faces)
    for rule in ("ib", "hybrid"):
        moved = transfer_groups(shape, target, groups, Settings(k=8, sample_ratio=0.2, output_rule=rule), map_mode="auto")
        sane(moved, len(vertices))
        assert moved.report["map"]["mode"] == "spatial" and moved.report["warnings"] == [], moved.report
        error = transfer_error(groups["half"][order], moved, target)
        # the spatial map of a re-indexed copy is exact, so the hybrid pulls the group back unchanged
        assert error < (IB_ERROR if rule == "ib" else 1e-6), (rule, error)


def test_a_single_triangle_works_with_k_2():
    vertices = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    shape = Shape(vertices, [[0, 1, 2]])
    result = approximate_groups(shape, {"one": np.array([1.0, 0.0, 0.0])}, Settings(k=2))
    sane(result, 3)
    with pytest.raises(InputError, match="smaller than"):
        approximate_groups(shape, {"one": np.ones(3)}, Settings(k=3))


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        (np.zeros((0, 3)), np.zeros((0, 3), dtype=int), "the mesh has no vertices"),
        (np.array([[0.0, 0, 0], [1, 1, 1], [2, 2, 2]]), [[0, 1, 2]], "no face with non-zero area"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), [[0, 0, 1]], "no face with non-zero area"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [0, np.inf, 0]]), [[0, 1, 2]], r"non-finite vertex coordinates \(NaN or infinity\)"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), [[0, 1, 3]], r"face indices must lie in \[0, 2\]"),
    ],
    ids=["empty", "only degenerate faces", "repeated corner", "non-finite", "index out of range"],
)
def test_broken_meshes_fail_clearly(vertices, faces, message):
    with pytest.raises(InputError, match=message):
        Shape(vertices, faces)


@pytest.mark.parametrize("value", [0.0, 1.0], ids=["all-zero", "all-one"])
def test_constant_groups(value):
    mesh = trimesh.creation.icosphere(subdivisions=3)
    shape = Shape(mesh.vertices, mesh.faces)
    result = approximate_groups(shape, {"c": np.full(len(mesh.vertices), value)}, Settings(k=20))
    sane(result, len(mesh.vertices))
    if value == 0.0:
        assert not result.weights.any()
    else:
        assert result.report["groups"]["c"]["approximation_error"] < 0.2


def assert_atoms_follow_the_drawn_parameters(shape, options):
    """The source's basis (kept with the shape) has one centre per ``sample ratio`` of the vertices, one atom per
    centre and τ, and each atom is ``|g| > γ max|g|`` of its Gaussian (Alg. 1); entries within 1e-5 of the
    threshold may flip (single precision)."""
    from ib_addon.sampling import sample_count
    from ib_addon.transfer import kept_basis

    basis = kept_basis(shape, options.k, options)
    assert basis.samples.size == sample_count(shape.vertex_count, options.sample_ratio, options.max_samples)
    gaussians = basis.size - basis.piece_atoms
    assert gaussians == basis.samples.size * len(options.taus)
    magnitude = np.abs(shape.spectrum(options.k).eigenvectors @ basis.coefficients[:, :gaussians])
    relative = magnitude / np.maximum(magnitude.max(axis=0), 1e-300)
    clear = np.abs(relative - options.gamma) > 1e-5
    assert np.array_equal((basis.matrix[:, :gaussians].toarray() > 0)[clear], (relative > options.gamma)[clear])


@st.composite
def random_meshes(draw):
    """Convex hulls of random points, randomly scaled, optionally with loose vertices."""
    count = draw(st.integers(min_value=12, max_value=80))
    seed = draw(st.integers(min_value=0, max_value=2**16))
    rng = np.random.default_rng(seed)
    points = rng.standard_normal((count, 3)) * rng.uniform(0.2, 2.0, size=3)
    hull = ConvexHull(points)
    scale = 10.0 ** draw(st.integers(min_value=-3, max_value=3))
    vertices = points * scale
    if draw(st.booleans()):
        vertices = np.vstack([vertices, rng.standard_normal((3, 3))])
    return vertices, hull.simplices, seed, len(hull.vertices)


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    mesh=random_meshes(),
    k=st.integers(min_value=2, max_value=10),
    gamma=st.floats(min_value=0.05, max_value=0.95),
    ratio=st.floats(min_value=0.05, max_value=1.0),
    taus=st.lists(st.floats(min_value=1e-4, max_value=0.1), min_size=1, max_size=3),
    method=st.sampled_from(["sparse", "lstsq"]),
    rule=st.sampled_from(["ib", "hybrid"]),
)
def test_random_meshes_and_parameters_give_sane_deterministic_output(mesh, k, gamma, ratio, taus, method, rule):
    """Every example runs (k is kept below the hull's vertex count, the one limit a valid hull can meet): the group
    moves onto a re-indexed copy through the estimated (spatial) map, twice with the same bits."""
    vertices, faces, seed, surface_vertices = mesh
    options = Settings(k=min(k, surface_vertices - 1), gamma=gamma, sample_ratio=ratio, taus=tuple(taus),
                       coefficients=method, output_rule=rule)
    group = (vertices[:, 0] > np.median(vertices[:, 0])).astype(float)
    target_vertices, target_faces, order = reindexed(vertices, faces, seed)
    runs = []
    for _ in range(2):
        source, target = Shape(vertices, faces), Shape(target_vertices, target_faces)
        moved = transfer_groups(source, target, {"g": group}, options, map_mode="auto")
        runs.append(moved.weights)
    assert moved.report["map"]["mode"] == "spatial"
    sane(moved, len(vertices))
    assert np.array_equal(runs[0], runs[1])
    assert_atoms_follow_the_drawn_parameters(source, options)
    if rule == "hybrid":  # the exact map's pull-back
        assert transfer_error(group[order] * (target.input_mass > 0), moved, target) < 1e-6
    else:  # eq. 13 through a map that only re-orders the vertices gives back the source's own approximation
        approximated = approximate_groups(Shape(vertices, faces), {"g": group}, options)
        assert np.allclose(moved.weights, approximated.weights[order], atol=1e-9)
        assert (not moved.weights.any()) == bool(moved.report["warnings"])  # an empty output is reported
