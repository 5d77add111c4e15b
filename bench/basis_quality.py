"""The indicator basis' quality bar: ``python -m bench basis_quality``.

On the bundled human at rest (source) and a posed copy (target, identity
ground truth), over R random geodesic balls (:mod:`bench.regions`),
at each k: the approximation error (eq. 14) and the transfer error (eq. 15)
of the indicator basis (eq. 9, the default coefficients, and eq. 8) and of
the standard eigenbasis (**std**), with the ground-truth functional map
``C = Φ_Nᵀ A_N Φ_M``. The bar (the qualitative result of the paper's
Tables 1 and 2): the indicator basis (eq. 9) below std at every k, for
both errors. Exit status 0 when it holds, 1 when it does not.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from ib_addon.cli_arguments import OneLineParser
from ib_addon.correspondence import active_p2p
from ib_addon.indicator_basis import IndicatorBasis
from ib_addon.maps import functional_map_from_p2p
from ib_addon.metrics import relative_error
from ib_addon.settings import DEFAULT_RHO
from ib_addon.shape import Shape
from . import competitors as comp
from .regions import random_regions

DIMS = (10, 30, 50, 70, 90)
DEFAULT_POSE = "walking"


def evaluate(source: Shape, target: Shape, p2p: np.ndarray, dims=DIMS, regions: int = 100, seed: int = 0) -> list[dict]:
    """Mean errors of std, ours (eq. 9) and ours (8) at each k; ``p2p`` over active vertices."""
    functions = random_regions(source, regions, seed).indicators
    truth = functions[p2p]
    k_max = max(dims)
    phi_m = source.spectrum(k_max).eigenvectors
    phi_n = target.spectrum(k_max).eigenvectors
    samples = source.farthest_point_samples(0.05, seed)
    inputs = source.to_input(functions)
    rows = []
    for k in dims:
        C = functional_map_from_p2p(phi_n[:, :k], target.mass, phi_m[:, :k], p2p)
        basis = IndicatorBasis.build(source, k, seed=seed, samples=samples)
        moved = basis.transfer(target, C)
        row = {
            "k": k,
            "std approx": relative_error(functions, comp.std_approximation(phi_m[:, :k], source.mass, functions), source.mass).mean(),
            "std transfer": relative_error(truth, comp.std_transfer(phi_m, source.mass, phi_n, C, functions), target.mass).mean(),
        }
        for label, method in (("ours", "sparse"), ("ours (8)", "lstsq")):
            alpha = basis.encode(inputs, method=method, rho=DEFAULT_RHO)
            row[f"{label} approx"] = relative_error(functions, basis.matrix @ alpha, source.mass).mean()
            row[f"{label} transfer"] = relative_error(truth, moved.matrix @ alpha, target.mass).mean()
        rows.append({key: value if key == "k" else float(value) for key, value in row.items()})
    return rows


def passes(rows: list[dict]) -> bool:
    """The bar: ours (eq. 9) below std in approximation and in transfer, at every k."""
    return all(r["ours approx"] < r["std approx"] and r["ours transfer"] < r["std transfer"] for r in rows)


def markdown(rows: list[dict]) -> str:
    columns = ["std approx", "ours approx", "ours (8) approx", "std transfer", "ours transfer", "ours (8) transfer"]
    lines = ["| k | " + " | ".join(columns) + " | ours < std |", "|" + " --- |" * (len(columns) + 2)]
    for r in rows:
        ok = r["ours approx"] < r["std approx"] and r["ours transfer"] < r["std transfer"]
        lines.append(f"| {r['k']} | " + " | ".join(f"{r[c]:.3f}" for c in columns) + f" | {'yes' if ok else 'NO'} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    from . import makehuman

    parser = OneLineParser(prog="python -m bench basis_quality", description=__doc__.split("\n\n")[0])
    parser.add_argument("--pose", default=DEFAULT_POSE, choices=list(makehuman.POSES), help="target pose (default %(default)s)")
    parser.add_argument("--regions", type=int, default=100)
    parser.add_argument("--dims", type=int, nargs="+", default=list(DIMS))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", help="also write the rows to this JSON file")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    body = makehuman.load_body()
    source = Shape(body.vertices, body.faces, name="rest")
    target = Shape(makehuman.pose_body(body, makehuman.POSES[args.pose]), body.faces, name=args.pose)
    identity = active_p2p(source, target, np.arange(target.input_vertex_count))
    rows = evaluate(source, target, identity, tuple(args.dims), args.regions, args.seed)
    ok = passes(rows)
    print(f"rest -> {args.pose}, {source.vertex_count} vertices, {args.regions} random geodesic balls, seed {args.seed}")
    print(markdown(rows))
    print(f"bar (ours below std at every k, approximation and transfer): {'PASS' if ok else 'FAIL'}  ({time.perf_counter() - start:.0f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps({"pose": args.pose, "rows": rows, "pass": ok}, indent=1))
    sys.stdout.flush()
    return 0 if ok else 1
