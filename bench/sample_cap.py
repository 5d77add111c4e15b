"""``python -m bench sample_cap``: what capping the number of centres costs in accuracy.

On the human subdivided to about 53K vertices (source) and the same mesh
stretched and bent (target, identity map, the meshes of ``bench speed``),
over 100 random geodesic balls: the approximation error (eq. 14) and the
transfer error (eq. 15) of the indicator basis with the paper's 5 % of the
vertices as centres and with fewer (the first ones of the same
farthest-point order, which is what ``max_samples`` gives), for the sparse
(eq. 9) and the least-squares (eq. 8) coefficients, and the seconds of
building both bases.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from ib_addon.indicator_basis import IndicatorBasis
from ib_addon.maps import functional_map_from_p2p
from ib_addon.metrics import relative_error
from ib_addon.settings import DEFAULT_SAMPLE_RATIO
from ib_addon.shape import Shape
from .regions import random_regions
from .speed import deformed, test_mesh


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench sample_cap", description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=53514, help="vertices (about; default %(default)s)")
    parser.add_argument("--k", type=int, default=100)
    parser.add_argument("--counts", type=int, nargs="+", default=[0, 2000, 1000, 670], help="centres; 0: 5 %% of the vertices")
    parser.add_argument("--regions", type=int, default=100)
    parser.add_argument("--folder", default=None, help="mesh cache folder (default: as bench speed)")
    args = parser.parse_args(argv)
    folder = Path(args.folder or Path(tempfile.gettempdir()) / "ib_addon_bench_speed")
    folder.mkdir(parents=True, exist_ok=True)
    vertices, faces = test_mesh(args.size, folder)
    source, target = Shape(vertices, faces), Shape(deformed(vertices), faces)
    functions = random_regions(source, args.regions, 0).indicators
    inputs = source.to_input(functions)
    phi_m = source.spectrum(args.k).eigenvectors
    phi_n = target.spectrum(args.k).eigenvectors
    C = functional_map_from_p2p(phi_n, target.mass, phi_m, np.arange(source.vertex_count))
    order = source.farthest_point_samples(DEFAULT_SAMPLE_RATIO, 0)
    print(f"{source.vertex_count} vertices, k = {args.k}, {args.regions} random geodesic balls, identity map")
    print("| centres | eq. 9 approximation | eq. 9 transfer | eq. 8 approximation | eq. 8 transfer | seconds (both bases) |")
    print("|---|---|---|---|---|---|")
    for count in args.counts:
        samples = order if count <= 0 else order[:count]
        start = time.perf_counter()
        basis = IndicatorBasis.build(source, args.k, samples=samples)
        moved = basis.transfer(target, C)
        seconds = time.perf_counter() - start
        cells = []
        for method in ("sparse", "lstsq"):
            alpha = basis.encode(inputs, method=method)
            cells.append(relative_error(functions, basis.matrix @ alpha, source.mass).mean())
            cells.append(relative_error(functions, moved.matrix @ alpha, target.mass).mean())
        label = f"{samples.size} (5 %)" if count <= 0 else str(samples.size)
        print(f"| {label} | " + " | ".join(f"{c:.4f}" for c in cells) + f" | {seconds:.1f} |", flush=True)
    return 0
