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
