"""``python -m bench spectrum``: the k-eigenpair spectrum on large meshes against plain eigsh.

For each mesh size (the human of ``bench speed``: 53K, 214K, 856K vertices)
and each solver, a fresh subprocess prepares the shape, then times
``laplacian_spectrum(W, A, k, method)`` alone and records its peak resident
memory (``ru_maxrss``, so the preparation is included). The baseline
``eigsh`` is the plain ``scipy.sparse.linalg.eigsh(W, k, M=A, sigma=σ)``.
Printed per solver: seconds, peak memory, the speed-up over the baseline
measured in the same run, the largest relative eigenvalue error against
the baseline, and the largest principal angle (mass inner product) between
the computed eigenspace and the baseline's, for all k vectors and for the
first k - 10 (whose span is well defined even when λ_k is nearly tied with
λ_{k+1}).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from .paths import REPOSITORY
from .speed import peak_megabytes, principal_angles_degrees, test_mesh

DEFAULT_SIZES = (53514, 214050)
SOLVERS = ("eigsh", "arpack", "block-lanczos", "interior-lanczos")


def worker(size: int, folder: Path, k: int, solver: str) -> None:
    """Time one solver on one mesh; write ``<solver>-<size>.json`` and ``.npz`` to ``folder``."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from ib_addon.shape import Shape
    from ib_addon.spectrum import SHIFT, laplacian_spectrum

    vertices, faces = test_mesh(size, folder)
    shape = Shape(vertices, faces)
    stiffness, mass = shape.stiffness, shape.mass
    start = time.perf_counter()
    if solver == "eigsh":
        values, vectors = spla.eigsh(stiffness, k, M=sp.diags(mass), sigma=SHIFT)
        order = np.argsort(values)
        values, vectors = values[order], vectors[:, order]
    else:
        spectrum = laplacian_spectrum(stiffness, mass, k, method=solver)
        values, vectors = spectrum.eigenvalues, spectrum.eigenvectors
    seconds = time.perf_counter() - start
    out = folder / f"{solver}-{size}"
    np.savez(out.with_suffix(".npz"), eigenvalues=values, eigenvectors=vectors, mass=mass)
    report = {"vertices": int(mass.size), "seconds": seconds, "peak_mb": peak_megabytes()}
    out.with_suffix(".json").write_text(json.dumps(report))


def agreement(ours: Path, base: Path, k: int) -> dict:
    """Largest relative eigenvalue error (positive baseline eigenvalues) and principal angles in degrees."""
    with np.load(ours) as a, np.load(base) as b:
        va, vb, ea, eb, mass = a["eigenvalues"], b["eigenvalues"], a["eigenvectors"], b["eigenvectors"], a["mass"]
    eb = eb / np.sqrt(np.einsum("ij,i,ij->j", eb, mass, eb))
    positive = vb > 1e-8 * vb.max()
    return {
        "eigenvalue_error": float((np.abs(va[positive] - vb[positive]) / vb[positive]).max()),
        "angle_deg": float(principal_angles_degrees(ea, eb, mass).max()),
        "angle_first_deg": float(principal_angles_degrees(ea[:, : k - 10], eb, mass).max()),
    }


def run(size: int, folder: Path, k: int, solver: str) -> dict:
    command = [sys.executable, "-m", "bench", "spectrum", "--worker", solver, "--sizes", str(size),
               "--k", str(k), "--folder", str(folder)]
    subprocess.run(command, check=True, cwd=REPOSITORY)
    return json.loads((folder / f"{solver}-{size}.json").read_text())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench spectrum", description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES), help="vertex counts (about)")
    parser.add_argument("--k", type=int, default=100)
    parser.add_argument("--solvers", nargs="+", choices=SOLVERS, default=list(SOLVERS),
                        help="eigsh is the baseline the others are compared with")
    parser.add_argument("--repeats", type=int, default=1, help="runs per solver and size (medians are printed)")
    parser.add_argument("--folder", default=None, help="where meshes and results are kept (default: a temp folder)")
    parser.add_argument("--worker", choices=SOLVERS, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", category=RuntimeWarning, module="trimesh")
    folder = Path(args.folder or Path(tempfile.gettempdir()) / "ib_addon_bench_speed")
    folder.mkdir(parents=True, exist_ok=True)
    if args.worker:
        worker(args.sizes[0], folder, args.k, args.worker)
        return 0
    print(f"bench spectrum: k = {args.k}, {os.cpu_count()} cores, medians of {args.repeats} run(s)")
    for size in args.sizes:
        test_mesh(size, folder)
        results = {}
        for solver in args.solvers:
            runs = [run(size, folder, args.k, solver) for _ in range(args.repeats)]
            results[solver] = {
                "vertices": runs[0]["vertices"],
                "seconds": float(np.median([r["seconds"] for r in runs])),
                "peak_mb": float(np.median([r["peak_mb"] for r in runs])),
            }
        print(f"\n{next(iter(results.values()))['vertices']} vertices")
        for solver, result in results.items():
            line = f"  {solver:17s} {result['seconds']:7.2f} s  peak {result['peak_mb']:6.0f} MB"
            if "eigsh" in results and solver != "eigsh":
                quality = agreement(folder / f"{solver}-{size}.npz", folder / f"eigsh-{size}.npz", args.k)
                line += (f"  speed-up {results['eigsh']['seconds'] / result['seconds']:5.2f}x"
                         f"  max eigenvalue error {quality['eigenvalue_error']:.1e}"
                         f"  max angle {quality['angle_deg']:.1e} deg (first k-10: {quality['angle_first_deg']:.1e})")
            print(line, flush=True)
    return 0
