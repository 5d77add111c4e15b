"""bench spectrum: its agreement figures, and one small end-to-end run."""

import re

import numpy as np
import trimesh

from bench import spectrum as bench
from ib_addon.laplacian import cotangent_stiffness, lumped_mass
from ib_addon.mesh import prepare_mesh
from ib_addon.spectrum import laplacian_spectrum


def saved(path, values, vectors, mass):
    np.savez(path, eigenvalues=values, eigenvectors=vectors, mass=mass)
    return path


def test_agreement_measures_eigenvalue_errors_and_angles(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=3)
    v = sphere.vertices * (1 + 0.15 * np.sin(3 * sphere.vertices[:, [0]]) * np.cos(2 * sphere.vertices[:, [1]]))
    prepared = prepare_mesh(v, sphere.faces)
    stiffness, mass = cotangent_stiffness(prepared.vertices, prepared.faces), lumped_mass(prepared.vertices, prepared.faces)
    k = 20
    exact = laplacian_spectrum(stiffness, mass, k + 1, method="dense")
    values, vectors = exact.eigenvalues[:k], exact.eigenvectors[:, :k]
    base = saved(tmp_path / "base.npz", values, 3.0 * vectors, mass)  # scale is normalised away
    same = bench.agreement(saved(tmp_path / "same.npz", values, -vectors, mass), base, k)
    assert same["eigenvalue_error"] < 1e-12 and same["angle_deg"] < 1e-5 and same["angle_first_deg"] < 1e-5
    # the last vector swapped for the next eigenvector: 90 degrees in all k, none in the first k - 10
    swapped = np.column_stack([vectors[:, :-1], exact.eigenvectors[:, k]])
    shifted = values * np.r_[np.ones(k - 1), 1.01]
    off = bench.agreement(saved(tmp_path / "off.npz", shifted, swapped, mass), base, k)
    assert abs(off["eigenvalue_error"] - 0.01) < 1e-9
    assert abs(off["angle_deg"] - 90.0) < 1e-4 and off["angle_first_deg"] < 1e-5


def test_bench_prints_one_line_per_solver(tmp_path, capsys):
    status = bench.main(["--sizes", "7000", "--k", "20", "--folder", str(tmp_path)])
    assert status == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines if line.startswith("  ")] == list(bench.SOLVERS)
    for line in lines:
        if line.startswith("  interior-lanczos"):
            error = float(re.search(r"max eigenvalue error (\S+)", line).group(1))
            assert error < 1e-6
