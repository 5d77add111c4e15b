import numpy as np
import pytest
from scipy.spatial import cKDTree

from ib_addon import IndicatorBasis, InputError, Settings, Shape, approximate_groups, relative_error, transfer_groups
from ib_addon.maps import functional_map_from_p2p, p2p_from_functional_map
from conftest import geodesic_balls
from shapes import bent_reindexed

SETTINGS = Settings(k=30)
PAPER = Settings(k=30, output_rule="ib")  # eq. 13 alone


@pytest.fixture(scope="module")
def shape(fine_sphere):
    return Shape(*fine_sphere)


@pytest.fixture(scope="module")
def groups(shape):
    balls = geodesic_balls(shape, 3, seed=5)
    return {f"ball{j}": balls[:, j] for j in range(balls.shape[1])}


def test_identity_transfer_reproduces_the_approximation(shape, groups):
    approx = approximate_groups(shape, groups, SETTINGS)
    moved = transfer_groups(shape, shape, groups, PAPER, map_mode="identity")
    assert moved.names == list(groups)
    assert np.allclose(moved.weights, approx.weights)
    assert moved.report["map"]["mode"] == "identity"
    for name in groups:
        assert moved.report["groups"][name]["approximation_error"] < 0.3


def test_transfer_to_a_reindexed_copy_with_its_point_map(fine_sphere, shape, groups):
    vertices, faces = fine_sphere
    rng = np.random.default_rng(0)
    order = rng.permutation(len(vertices))  # target vertex i is source vertex order[i]
    inverse = np.argsort(order)
    target = Shape(vertices[order], inverse[faces])
    moved = transfer_groups(shape, target, groups, SETTINGS, map_mode="p2p", p2p=order)
    direct = transfer_groups(shape, shape, groups, SETTINGS, map_mode="identity")
    assert np.allclose(moved.weights, direct.weights[order], atol=1e-6)


def test_transfer_with_more_target_eigenfunctions(shape, groups):
    moved = transfer_groups(shape, shape, groups, Settings(k=30, k_target=50), map_mode="identity")
    truth = np.stack(list(groups.values()), axis=1)
    assert relative_error(truth, moved.weights, shape.input_mass).mean() < 0.3
    assert moved.report["parameters"]["k_target"] == 50


def test_outputs_are_weights_in_unit_interval(shape, groups):
    result = approximate_groups(shape, groups, SETTINGS)
    assert result.weights.min() >= 0.0 and result.weights.max() <= 1.0
    assert set(result.report["seconds"]) == {"spectrum", "basis", "coefficients"}


def test_functional_map_round_trip_recovers_the_identity(shape):
    phi = shape.spectrum(30).eigenvectors
    c = functional_map_from_p2p(phi, shape.mass, phi, np.arange(shape.vertex_count))
    assert np.allclose(c, np.eye(30), atol=1e-8)
    p2p = p2p_from_functional_map(c, phi, phi)
    assert np.mean(p2p == np.arange(shape.vertex_count)) > 0.95


def test_group_and_map_validation(shape, groups):
    with pytest.raises(InputError, match="weights"):
        approximate_groups(shape, {"short": np.ones(5)}, SETTINGS)
    with pytest.raises(InputError, match="non-finite"):
        approximate_groups(shape, {"nan": np.full(shape.input_vertex_count, np.nan)}, SETTINGS)
    with pytest.raises(InputError, match="no vertex groups"):
        approximate_groups(shape, {}, SETTINGS)
    with pytest.raises(InputError, match="smaller than"):
        approximate_groups(shape, groups, Settings(k=shape.vertex_count))
    with pytest.raises(InputError, match="point map"):
        transfer_groups(shape, shape, groups, SETTINGS, map_mode="p2p", p2p=np.zeros(3, dtype=int))
    with pytest.raises(InputError, match="lie in"):
        transfer_groups(shape, shape, groups, SETTINGS, map_mode="p2p", p2p=np.full(shape.input_vertex_count, 10**7))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"gamma": 1.0}, "gamma"),
        ({"gamma": 0.0}, "gamma"),
        ({"sample_ratio": 0.0}, "sample ratio"),
        ({"sample_ratio": 1.5}, "sample ratio"),
        ({"max_samples": -1}, "max samples"),
        ({"max_samples": 2.5}, "max samples"),
        ({"k": 1}, "k must"),
        ({"taus": (0.01, -1.0)}, "tau"),
        ({"taus": ()}, "tau"),
        ({"rho": -1.0}, "rho"),
        ({"coefficients": "magic"}, "coefficients"),
    ],
)
def test_settings_reject_out_of_range_values(kwargs, message):
    with pytest.raises(InputError, match=message):
        Settings(**kwargs)


def test_scale_invariance(bumpy):
    """The paper's rule through an estimated intrinsic map onto a bent, re-indexed copy: both meshes 1000 times
    larger give the same weights (the method works at unit area)."""
    vertices, faces = bumpy
    target_vertices, target_faces, order = bent_reindexed(vertices, faces)
    balls = geodesic_balls(Shape(vertices, faces), 2, seed=1)
    groups = {"a": balls[:, 0], "b": balls[:, 1]}
    runs = [
        transfer_groups(Shape(vertices * s, faces), Shape(target_vertices * s, target_faces), groups, Settings(k=20, output_rule="ib"), map_mode="intrinsic")
        for s in (1.0, 1000.0)
    ]
    assert runs[0].report["map"]["mode"] == "intrinsic"
    # a zero output scores 1.0; the source's own approximation at k = 20 scores 0.21 and 0.38
    assert relative_error(balls[order], runs[0].weights, Shape(target_vertices, target_faces).input_mass).max() < 0.75
    assert np.abs(runs[0].weights - runs[1].weights).max() < 1e-12


@pytest.mark.parametrize("method", ["sparse", "lstsq"])
def test_weights_of_any_magnitude_are_coded_alike(shape, groups, method):
    """Coding is linear: f · 2^e gives the coefficients · 2^e exactly, and 1e±300 neither overflows nor underflows."""
    settings = Settings(k=30, coefficients=method)
    basis = IndicatorBasis.build(shape, 30, sample_ratio=0.05)
    values = np.stack(list(groups.values()), axis=1)
    plain = basis.encode(values, method=method)
    assert np.array_equal(basis.encode(values * 2.0**600, method=method), plain * 2.0**600)
    reference = approximate_groups(shape, groups, settings).report["groups"]
    for scale in (1e300, 1e-300):
        with np.errstate(all="raise"):
            result = approximate_groups(shape, {name: g * scale for name, g in groups.items()}, settings)
        assert not result.report["warnings"]
        for name in groups:
            error = result.report["groups"][name]["approximation_error"]
            assert error == pytest.approx(reference[name]["approximation_error"], rel=1e-9)
    assert relative_error(values * 1e300, values * 1e300 * 0.5, shape.input_mass) == pytest.approx(0.25)


def test_loose_vertices_get_zero_weight(fine_sphere, groups):
    vertices, faces = fine_sphere
    padded = np.vstack([vertices, [[9.0, 9.0, 9.0]]])
    source = Shape(padded, faces)
    padded_groups = {name: np.append(values, 1.0) for name, values in groups.items()}
    result = transfer_groups(source, source, padded_groups, SETTINGS)
    assert result.weights.shape == (len(padded), len(groups))
    assert np.all(result.weights[-1] == 0.0)


@pytest.mark.parametrize("rule", ["ib", "hybrid"])
def test_same_input_gives_bit_identical_output(bumpy, rule):
    """Two runs from fresh shapes, the map estimated each time (intrinsic, onto a bent, re-indexed copy): the same bits."""
    vertices, faces = bumpy
    target_vertices, target_faces, order = bent_reindexed(vertices, faces)
    balls = geodesic_balls(Shape(vertices, faces), 3, seed=5)
    groups = {f"ball{j}": balls[:, j] for j in range(3)}
    runs = [
        transfer_groups(Shape(vertices, faces), Shape(target_vertices, target_faces), groups, Settings(k=20, output_rule=rule), map_mode="intrinsic")
        for _ in range(2)
    ]
    assert runs[0].report["map"]["mode"] == "intrinsic"
    assert relative_error(balls[order], runs[0].weights, Shape(target_vertices, target_faces).input_mass).max() < 0.75
    assert np.array_equal(runs[0].weights, runs[1].weights)


def test_a_collapsed_point_map_is_reported(shape, groups):
    n = shape.input_vertex_count
    rng = np.random.default_rng(0)
    good = transfer_groups(shape, shape, groups, SETTINGS, map_mode="p2p", p2p=np.arange(n))
    assert good.report["warnings"] == []
    near_one_point = np.argsort(np.linalg.norm(shape.mesh.vertices - shape.mesh.vertices[0], axis=1))[:5]
    collapsed = transfer_groups(shape, shape, groups, SETTINGS, map_mode="p2p", p2p=rng.choice(near_one_point, n))
    assert "reaches only" in collapsed.report["warnings"][0]
    assert transfer_groups(shape, shape, groups, SETTINGS, map_mode="identity").report["warnings"] == []


def test_a_scattered_point_map_is_reported(shape, groups):
    n = shape.input_vertex_count
    rng = np.random.default_rng(1)
    scattered = transfer_groups(shape, shape, groups, SETTINGS, map_mode="p2p", p2p=rng.permutation(n))
    assert len(scattered.report["warnings"]) == 1 and "far apart" in scattered.report["warnings"][0]
    # a tenth of the vertices sent anywhere: still a map whose groups hold, no warning
    noisy = np.arange(n)
    moved = rng.random(n) < 0.1
    noisy[moved] = rng.integers(n, size=int(moved.sum()))
    assert transfer_groups(shape, shape, groups, SETTINGS, map_mode="p2p", p2p=noisy).report["warnings"] == []


def test_groups_that_come_out_empty_are_reported(shape, groups):
    speck = np.zeros(shape.input_vertex_count)
    speck[0] = 1.0  # one vertex: too small for any atom at this price
    some = {**groups, "speck": speck}
    costly = Settings(k=30, rho=1e9, output_rule="ib")
    approximated = approximate_groups(shape, some, costly)
    assert not approximated.weights[:, -1].any()
    assert len(approximated.report["warnings"]) == 1 and "'speck'" in approximated.report["warnings"][0]
    moved = transfer_groups(shape, shape, some, costly, map_mode="identity")
    assert any("empty on the target" in w for w in moved.report["warnings"])
    assert approximate_groups(shape, groups, SETTINGS).report["warnings"] == []


def test_a_spatial_map_between_surfaces_apart_is_reported(fine_sphere):
    vertices, faces = fine_sphere
    source = Shape(vertices, faces)
    apart = Shape(vertices + np.array([5.0, 0.0, 0.0]), faces[:, ::-1].copy())  # other topology, far away
    groups = {"cap": (vertices[:, 2] > 0.3).astype(float)}
    warned = transfer_groups(source, apart, groups, SETTINGS, map_mode="spatial")
    assert any("spatial map is likely wrong" in w for w in warned.report["warnings"])
    near = Shape(vertices * 1.001, faces[:, ::-1].copy())
    assert transfer_groups(source, near, groups, SETTINGS, map_mode="spatial").report["warnings"] == []


def test_weight_on_loose_vertices_only_is_no_news(fine_sphere):
    vertices, faces = fine_sphere
    shape = Shape(np.vstack([vertices, [[3.0, 0.0, 0.0]]]), faces)  # one loose vertex
    loose_only = np.zeros(shape.input_vertex_count)
    loose_only[-1] = 1.0
    assert approximate_groups(shape, {"loose": loose_only}, SETTINGS).report["warnings"] == []


# ---------------------------------------------------------------- output rules


def test_identity_pull_back_copies_the_groups(shape, groups):
    truth = np.stack(list(groups.values()), axis=1)
    for rule in ("pointmap", "hybrid"):
        moved = transfer_groups(shape, shape, groups, Settings(k=30, output_rule=rule), map_mode="identity")
        assert np.array_equal(moved.weights, np.clip(truth, 0, 1)) and moved.report["output_rule"] == rule
        assert moved.report["trusted_share"] == 1.0
    assert "trusted_share" not in transfer_groups(shape, shape, groups, PAPER, map_mode="identity").report


def test_a_pull_back_through_a_known_map_needs_no_target_spectrum(fine_sphere, groups):
    """Identity or a continuous given point map with the hybrid or pointmap rule: the target's spectrum, C and
    basis are never built, and the groups come out as with them built (the map trusted everywhere)."""
    vertices, faces = fine_sphere
    source = Shape(vertices, faces)
    truth = np.clip(np.stack(list(groups.values()), axis=1), 0, 1)
    for mode, rule in (("auto", "hybrid"), ("identity", "hybrid"), ("identity", "pointmap"), ("p2p", "pointmap")):
        target = Shape(vertices * 2.0, faces)
        p2p = np.arange(len(vertices)) if mode == "p2p" else None
        moved = transfer_groups(source, target, groups, Settings(k=30, output_rule=rule), map_mode=mode, p2p=p2p)
        assert target.spectrum_k == 0, (mode, rule)
        assert np.array_equal(moved.weights, truth), (mode, rule)
        assert moved.report["groups"]["ball0"]["approximation_error"] < 0.3  # still from the source's basis
    target = Shape(vertices * 2.0, faces)
    transfer_groups(source, target, groups, PAPER, map_mode="identity")
    assert target.spectrum_k == 30  # eq. 13 needs the target's basis


def test_a_torn_given_map_builds_the_target_basis_late(shape, groups):
    """A given estimate of a point map that tears: the hybrid reads its C, and so the target's spectrum, in the
    transfer stage, with the same result as a p2p transfer that computes the spectrum up front."""
    from ib_addon.correspondence import map_from_p2p

    n = shape.input_vertex_count
    rng = np.random.default_rng(4)
    noisy = np.arange(n)
    moved = rng.random(n) < 0.05
    noisy[moved] = rng.integers(n, size=int(moved.sum()))
    vertices, faces = shape.mesh.vertices, shape.mesh.faces
    late = Shape(vertices, faces)
    estimate = map_from_p2p(shape, late, noisy, 30, 30)
    assert late.spectrum_k == 0
    result = transfer_groups(shape, late, groups, SETTINGS, map_estimate=estimate)
    assert late.spectrum_k == 30 and result.report["trusted_share"] < 1.0
    early = Shape(vertices, faces)
    assert np.array_equal(result.weights, transfer_groups(shape, early, groups, SETTINGS, map_mode="p2p", p2p=noisy).weights)
    assert early.spectrum_k == 30


def test_the_hybrid_refuses_to_combine_without_basis_values_where_it_distrusts_the_map():
    from ib_addon.output_rules import combine

    pulled = np.ones((3, 1))
    assert np.array_equal(combine("hybrid", None, pulled, np.ones(3)), pulled)
    with pytest.raises(ValueError, match="basis values"):
        combine("hybrid", None, pulled, np.array([1.0, 0.5, 1.0]))


def test_a_map_from_a_point_map_builds_c_once_when_read(shape):
    from ib_addon.correspondence import map_from_p2p

    other = Shape(shape.mesh.vertices * 3.0, shape.mesh.faces)
    estimate = map_from_p2p(shape, other, np.arange(shape.input_vertex_count), 30, 30, "identity")
    assert other.spectrum_k == 0
    c = estimate.functional_map
    assert c.shape == (30, 30) and other.spectrum_k == 30 and estimate.functional_map is c
    identity = np.arange(shape.vertex_count)
    assert np.array_equal(c, functional_map_from_p2p(other.spectrum(30).eigenvectors, other.mass, shape.spectrum(30).eigenvectors, identity))


def test_the_hybrid_keeps_the_basis_where_the_map_tears(shape, groups):
    """A tenth of the target vertices sent to random places: the pull-back speckles, the hybrid does not."""
    n = shape.input_vertex_count
    rng = np.random.default_rng(3)
    noisy = np.arange(n)
    moved = rng.random(n) < 0.1
    noisy[moved] = rng.integers(n, size=int(moved.sum()))
    truth = np.stack(list(groups.values()), axis=1)
    errors = {
        rule: relative_error(truth, transfer_groups(
            shape, shape, groups, Settings(k=30, output_rule=rule), map_mode="p2p", p2p=noisy
        ).weights, shape.input_mass).mean()
        for rule in ("ib", "pointmap", "hybrid")
    }
    assert errors["hybrid"] < 0.5 * min(errors["ib"], errors["pointmap"]), errors


def test_map_trust_of_continuous_and_torn_maps(fine_sphere):
    import trimesh

    from ib_addon.output_rules import map_trust, pull_back_matrix

    vertices, faces = fine_sphere
    source = Shape(vertices, faces)
    length = float(np.median(np.linalg.norm(np.subtract(*source.mesh.vertices[source.edges.T]), axis=1)))
    n = source.vertex_count

    def trust(target, p2p):
        return map_trust(source.mesh.vertices, target.mesh.vertices, target.edges, length, pull_back_matrix(p2p, n))

    identity = trust(source, np.arange(n))
    assert np.all(identity == 1.0)
    torn = np.arange(n)
    far = int(np.argmin(source.mesh.vertices[:, 2]))
    torn[0] = far  # vertex 0 sent to the opposite side
    w = trust(source, torn)
    ring = np.unique(source.edges[np.any(source.edges == 0, axis=1)])
    assert w[0] == 0.0 and np.all(w[ring[ring != 0]] > 0.5) and np.all(np.delete(w, ring) == 1.0)
    # a target finer than the source, each vertex to its nearest source vertex: trusted
    fine = trimesh.creation.icosphere(subdivisions=5)
    target = Shape(fine.vertices, fine.faces)
    nearest = cKDTree(source.mesh.vertices).query(target.mesh.vertices)[1]
    assert np.mean(trust(target, nearest) == 1.0) > 0.99


def test_a_spatial_pull_back_interpolates_within_faces(fine_sphere):
    """Onto a finer copy in place, the spatial map's barycentric pull-back reproduces a linear function closely."""
    import trimesh

    vertices, faces = fine_sphere
    source = Shape(vertices, faces)
    fine = trimesh.creation.icosphere(subdivisions=5)
    target = Shape(fine.vertices, fine.faces)
    ramp = {"ramp": 0.5 + 0.5 * vertices[:, 2]}
    moved = transfer_groups(source, target, ramp, Settings(k=30, output_rule="pointmap"), map_mode="spatial")
    expected = 0.5 + 0.5 * fine.vertices[:, 2]
    nearest = cKDTree(vertices).query(fine.vertices)[1]
    nearest_error = np.abs(ramp["ramp"][nearest] - expected).max()
    assert np.abs(moved.weights[:, 0] - expected).max() < 0.25 * nearest_error


def test_an_unknown_output_rule_is_refused():
    with pytest.raises(InputError, match="output rule must be one of hybrid, ib, pointmap"):
        Settings(output_rule="nearest")


def test_a_map_given_as_c_alone_is_pulled_back_through_its_point_map(shape, groups):
    """A MapEstimate without a point map (C only): the pull-back reads one from C."""
    from ib_addon.correspondence import MapEstimate

    phi = shape.spectrum(30).eigenvectors
    c = functional_map_from_p2p(phi, shape.mass, phi, np.arange(shape.vertex_count))
    given = MapEstimate(c, "given")
    truth = np.stack(list(groups.values()), axis=1)
    moved = transfer_groups(shape, shape, groups, Settings(k=30, output_rule="pointmap"), map_estimate=given)
    assert np.mean(np.all(moved.weights == np.clip(truth, 0, 1), axis=1)) > 0.99


def test_a_source_basis_is_built_once_per_shape_and_settings():
    import trimesh

    from ib_addon.transfer import shape_basis

    sphere = trimesh.creation.icosphere(subdivisions=3)
    shape = Shape(sphere.vertices, sphere.faces)
    settings = Settings(k=20)
    first = shape_basis(shape, 20, settings)
    assert shape_basis(shape, 20, settings) is first
    other = shape_basis(shape, 20, Settings(k=20, gamma=0.6))
    assert other is not first and shape_basis(shape, 20, settings) is not first  # one basis is kept: the last
    groups = {"cap": (sphere.vertices[:, 2] > 0.3).astype(float)}
    target = Shape(sphere.vertices * 2.0, sphere.faces)
    once = transfer_groups(shape, target, groups, Settings(k=20, output_rule="ib"))
    again = transfer_groups(shape, target, groups, Settings(k=20, output_rule="ib"))
    assert np.array_equal(once.weights, again.weights)
    shape.set_spectrum(shape.spectrum(20))  # a spectrum set from outside drops the kept bases
    assert shape_basis(shape, 20, settings) is not first
