"""ZoomOut steps (ib_addon.zoomout)."""

import numpy as np




def test_zoomout_fit_returns_c_not_its_transpose():
    from ib_addon.zoomout import fit_map

    rng = np.random.default_rng(7)
    basis = rng.normal(size=(400, 6))
    c = rng.normal(size=(6, 5))
    assert np.allclose(fit_map(basis, np.ones(400), basis @ c), c)

def test_fit_map_on_many_rows_solves_the_normal_equations_to_the_same_answer():
    from ib_addon import zoomout

    rng = np.random.default_rng(5)
    rows = zoomout.NORMAL_EQUATIONS_ROWS + 500
    basis, weights = rng.normal(size=(rows, 8)), rng.random(rows) + 0.1
    values = basis @ rng.normal(size=(8, 6)) + 0.01 * rng.normal(size=(rows, 6))
    root = np.sqrt(weights)[:, None]
    reference = np.linalg.lstsq(root * basis, root * values, rcond=None)[0]
    assert np.allclose(zoomout.fit_map(basis, weights, values), reference, atol=1e-10)


def test_zoomout_from_a_map_at_hand_descends_to_the_matches_of_the_exhaustive_search():
    """With the source's patches and a start, ZoomOut's point maps descend along the edges from the step before
    (and the jump vertices) instead of searching every candidate: from a map a fifth of which is scattered,
    a bent copy's map comes out as the exhaustive ZoomOut's, for a fraction of its nearest-neighbour work."""
    import trimesh

    from ib_addon import maps
    from ib_addon.maps import surface_patches
    from ib_addon.shape import Shape
    from ib_addon.zoomout import zoomout

    sphere = trimesh.creation.icosphere(5)
    vertices = np.asarray(sphere.vertices) * [1.0, 0.7, 1.4]
    bent = vertices.copy()
    bent[:, 0] += 0.3 * bent[:, 2] ** 2
    source, target = Shape(vertices, sphere.faces), Shape(bent, sphere.faces)
    phi_m, phi_n = source.spectrum(40).eigenvectors, target.spectrum(40).eigenvectors
    n = target.vertex_count
    rng = np.random.default_rng(0)
    rows = np.sort(rng.choice(n, 3000, replace=False))
    start = rows.copy()
    scattered = rng.choice(rows.size, rows.size // 5, replace=False)
    start[scattered] = rng.integers(0, n, scattered.size)
    initial = np.diag(np.sign(np.sum(phi_m[:, :10] * phi_n[:, :10] * source.mass[:, None], axis=0)))
    work = []
    counted = maps.nearest_by_products

    def counting(points, squared, queries):
        work.append(points.shape[0] * queries.shape[0] * points.shape[1])
        return counted(points, squared, queries)

    maps.nearest_by_products = counting
    try:
        _, exhaustive = zoomout(initial, phi_m, phi_n, 40, 5, rows, np.ones(rows.size))
        exhaustive_work, work[:] = sum(work), []
        _, descended = zoomout(initial, phi_m, phi_n, 40, 5, rows, np.ones(rows.size), patches=surface_patches(source),
                               start=start)
    finally:
        maps.nearest_by_products = counted
    assert np.mean(descended == exhaustive) > 0.95
    assert np.mean(descended[scattered] == exhaustive[scattered]) > 0.9  # the jump vertices reach the far starts
    assert sum(work) < 0.5 * exhaustive_work
