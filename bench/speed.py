"""``python -m bench speed``: seconds per stage and peak memory against mesh size.

Meshes: the bundled human body (first 13380 vertices of
``data/makehuman/base.obj``), a vertex-clustered copy of about 7K vertices,
and Loop subdivisions of it (53K, 214K, 856K vertices). Each size runs in a
fresh subprocess, so its peak resident memory (``ru_maxrss``) is its own:
one subprocess runs the whole pair (two spectra with k = 100, the basis on
the source, 24 groups coded, the basis on the target, decoding), another the
plain ``scipy.sparse.linalg.eigsh(W, k, M=A, sigma=σ)`` baseline on the
source. The target is the source bent and stretched (same connectivity,
identity map; ``--map intrinsic`` estimates the map instead, as for meshes
that do not share vertices; ``--map spatial`` takes closest points onto a
target that lies on the source, :func:`nearby`). Printed: seconds per stage, peak memory, the spectrum's
speed-up over the baseline, its eigenvalue errors and principal angles to
the baseline's eigenspace, and the time of the IB stages over the time of
the two eigensolves, medians over ``--repeats``: the basis's own cost
beside the spectra any spectral method needs, aimed at 0.10 or less so
that the indicator basis adds little to a pipeline that has the spectra. The target's
weights are made by the paper's rule (eq. 13) unless ``--output-rule``
says otherwise (the product's default, ``hybrid``, adds the pull-back
through the point map to the transfer stage).
"""

from __future__ import annotations

import argparse
import warnings
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ib_addon.output_rules import OUTPUT_RULES
from ib_addon.proxy import cell_clusters, cluster_means

import numpy as np

from .paths import MAKEHUMAN_DATA, REPOSITORY

DATA = MAKEHUMAN_DATA / "base.obj"
BODY_VERTICES = 13380
DEFAULT_SIZES = (7000, 13380, 53514, 214050)
#: The eigsh baseline runs up to this size (it needs minutes and gigabytes beyond).
BASELINE_LIMIT = 250_000
GROUPS = 24


def body_mesh() -> tuple[np.ndarray, np.ndarray]:
    """The closed body: first 13380 vertices and the faces using only them."""
    from ib_addon.io import load_mesh

    vertices, faces = load_mesh(DATA)
    faces = faces[np.all(faces < BODY_VERTICES, axis=1)]
    return vertices[:BODY_VERTICES], faces


def vertex_clusters(vertices: np.ndarray, faces: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertex clustering on a cubic grid (:func:`ib_addon.proxy.cell_clusters`) to about ``target`` vertices,
    the cell size found by bisection (40 halvings of [10⁻⁴, 1] times the longest extent).

    Returns each vertex's cluster (numbered from 0, -1 for a vertex whose
    cluster is in no remaining triangle) and the triangles between clusters
    (those whose corners fall in three different clusters).
    """
    low, high = 1e-4, 1.0
    extent = float(np.ptp(vertices, axis=0).max())
    for _ in range(40):
        clusters = cell_clusters(vertices, faces, 0.5 * (low + high) * extent)
        if clusters.count > target:
            low = 0.5 * (low + high)
        else:
            high = 0.5 * (low + high)
    return clusters.numbered()


def clustered(vertices: np.ndarray, faces: np.ndarray, target: int) -> tuple[np.ndarray, np.ndarray]:
    """The mesh vertex-clustered to about ``target`` vertices (:func:`vertex_clusters`)."""
    cluster, new_faces = vertex_clusters(vertices, faces, target)
    return cluster_means(vertices, cluster), new_faces


def test_mesh(size: int, folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """The human at about ``size`` vertices (cached as .npz in ``folder``).

    Loop subdivision multiplies the vertex count by about 4: the body is
    subdivided ``s`` times, the fewest that reach 90 % of ``size``; when
    that overshoots by more than 10 %, the result is clustered down to
    ``size`` (7K: the body clustered; 53K, 214K: subdivided only; 1M: the
    body subdivided 4 times to 3.4M vertices and clustered to 1.0M, a
    rough mesh with non-manifold spots where clustering joins close sheets).
    """
    path = folder / f"human-{size}.npz"
    if path.exists():
        with np.load(path, allow_pickle=False) as data:
            return data["vertices"], data["faces"]
    import trimesh

    vertices, faces = body_mesh()
    levels = 0
    while BODY_VERTICES * 4**levels < 0.9 * size:
        levels += 1
    for _ in range(levels):
        vertices, faces = trimesh.remesh.subdivide_loop(vertices, faces)
    if vertices.shape[0] > 1.1 * size:
        vertices, faces = clustered(vertices, faces, size)
    np.savez(path, vertices=vertices, faces=faces)
    return vertices, faces


def deformed(vertices: np.ndarray) -> np.ndarray:
    """The target: the source stretched and bent (a smooth non-rigid map)."""
    out = vertices * np.array([1.1, 0.95, 1.0])
    height = (vertices[:, 1] - vertices[:, 1].min()) / np.ptp(vertices[:, 1])
    out[:, 0] += 0.3 * np.sin(np.pi * height) * np.ptp(vertices[:, 0])
    return out


def nearby(vertices: np.ndarray) -> np.ndarray:
    """The target of ``--map spatial``: the source, every vertex moved by seeded noise of 0.1 % of its bounding box's diagonal.

    A surface lying on the source, as a retopologised copy does, with the
    identity as its truth.
    """
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    return vertices + 1e-3 * diagonal * np.random.default_rng(0).standard_normal(vertices.shape) / np.sqrt(3.0)


def groups_of(vertices: np.ndarray) -> dict[str, np.ndarray]:
    """24 patches: the Euclidean Voronoi cells of 24 fixed vertices."""
    seeds = vertices[np.linspace(0, vertices.shape[0] - 1, GROUPS).astype(int)]
    nearest = np.argmin(((vertices[:, None, :] - seeds[None]) ** 2).sum(-1), axis=1)
    return {f"patch{j:02d}": (nearest == j).astype(float) for j in range(GROUPS)}


def peak_megabytes() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def worker_pipeline(
    size: int, folder: Path, k: int, repeats: int, out: Path, map_mode: str = "identity", exhaustive: bool = False,
    output_rule: str = "ib",
) -> None:
    from ib_addon import maps
    from ib_addon.settings import Settings
    from ib_addon.shape import Shape
    from ib_addon.spectrum import laplacian_spectrum, select_method
    from ib_addon.transfer import transfer_groups

    if exhaustive:  # the point maps' nearest-neighbour searches over every vertex, for comparison
        maps.EXHAUSTIVE_PAIRS = float("inf")
    vertices, faces = test_mesh(size, folder)
    groups = groups_of(vertices)
    runs = []
    for _ in range(repeats):
        times = {}
        start = time.perf_counter()
        source = Shape(vertices, faces)
        target = Shape(nearby(vertices) if map_mode == "spatial" else deformed(vertices), faces)
        for shape in (source, target):
            shape.stiffness, shape.mass, shape.graph
        times["prepare"] = time.perf_counter() - start
        spectra = []
        for name, shape in (("spectrum_source", source), ("spectrum_target", target)):
            start = time.perf_counter()
            spectrum = laplacian_spectrum(shape.stiffness, shape.mass, k)
            times[name] = time.perf_counter() - start
            shape.set_spectrum(spectrum)
            spectra.append(spectrum)
        result = transfer_groups(source, target, groups, Settings(k=k, output_rule=output_rule), map_mode=map_mode)
        for stage, seconds in result.report["seconds"].items():
            if stage != "spectrum":
                times[stage] = seconds
        runs.append(times)
    median = {key: float(np.median([run[key] for run in runs])) for key in runs[0]}
    np.savez(out.with_suffix(".npz"), eigenvalues=spectra[0].eigenvalues, eigenvectors=spectra[0].eigenvectors)
    report = {
        "vertices": int(source.vertex_count),
        "method": select_method(source.vertex_count, k=k),
        "basis_size": int(result.report["basis_size"]),
        "samples": int(result.report["samples"]),
        "seconds": median,
        "peak_mb": peak_megabytes(),
        "map": result.report["map"]["mode"],
        # the target shares the source's vertices: each vertex's strongest group should stay the same
        "label_agreement": float(np.mean(np.argmax(result.weights, axis=1) == np.argmax(np.stack(list(groups.values()), 1), axis=1))),
    }
    out.write_text(json.dumps(report))


def worker_baseline(size: int, folder: Path, k: int, out: Path) -> None:
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from ib_addon.shape import Shape
    from ib_addon.spectrum import SHIFT

    vertices, faces = test_mesh(size, folder)
    shape = Shape(vertices, faces)
    W, mass = shape.stiffness, shape.mass
    start = time.perf_counter()
    values, vectors = spla.eigsh(W, k, M=sp.diags(mass), sigma=SHIFT)
    seconds = time.perf_counter() - start
    order = np.argsort(values)
    np.savez(out.with_suffix(".npz"), eigenvalues=values[order], eigenvectors=vectors[:, order])
    out.write_text(json.dumps({"seconds": seconds, "peak_mb": peak_megabytes()}))


def principal_angles_degrees(basis_a: np.ndarray, basis_b: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Principal angles between the spans of two A-orthonormal bases, in degrees (ascending)."""
    overlap = basis_a.T @ (mass[:, None] * basis_b)
    cosines = np.clip(np.linalg.svd(overlap, compute_uv=False), -1.0, 1.0)
    return np.sort(np.degrees(np.arccos(cosines)))


def compare(size: int, folder: Path, k: int, ours: Path, base: Path) -> dict:
    from ib_addon.shape import Shape

    vertices, faces = test_mesh(size, folder)
    mass = Shape(vertices, faces).mass
    with np.load(ours.with_suffix(".npz")) as a, np.load(base.with_suffix(".npz")) as b:
        va, vb = a["eigenvalues"], b["eigenvalues"]
        ea, eb = a["eigenvectors"], b["eigenvectors"]
    eb = eb / np.sqrt(np.einsum("ij,i,ij->j", eb, mass, eb))
    positive = vb > 1e-8 * vb.max()
    relative = np.abs(va[positive] - vb[positive]) / vb[positive]
    angles = principal_angles_degrees(ea, eb, mass)
    # angles of the first k - 10 computed eigenvectors to the baseline's first k (robust to a near-tie at k)
    inner = principal_angles_degrees(ea[:, : k - 10], eb, mass)
    return {
        "max_eigenvalue_error": float(relative.max()),
        "max_angle_deg": float(angles.max()),
        "max_angle_first_k_minus_10_deg": float(inner.max()),
        "gap_k": float(vb[k - 1] / vb[k - 2]) if k > 1 else 1.0,
    }


def run_worker(kind: str, size: int, folder: Path, k: int, repeats: int, map_mode: str = "identity", exhaustive: bool = False,
               output_rule: str = "ib") -> dict:
    out = folder / f"{kind}-{size}.json"
    command = [sys.executable, "-m", "bench", "speed", "--worker", kind, "--sizes", str(size),
               "--k", str(k), "--repeats", str(repeats), "--folder", str(folder), "--map", map_mode,
               "--output-rule", output_rule] + (["--exhaustive"] if exhaustive else [])
    subprocess.run(command, check=True, cwd=REPOSITORY)
    return json.loads(out.read_text())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench speed", description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES), help="vertex counts (about)")
    parser.add_argument("--k", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=3, help="repeats below 20K vertices (1 above)")
    parser.add_argument("--no-baseline", action="store_true", help=f"skip the eigsh baseline (always skipped above {BASELINE_LIMIT} vertices)")
    parser.add_argument("--folder", default=None, help="where generated meshes are cached (default: a temp folder)")
    parser.add_argument("--map", choices=["identity", "intrinsic", "spatial"], default="identity",
                        help="map of the pair: the known identity (default), the intrinsic estimate, or the "
                             "spatial map (closest points) onto a target lying on the source (bench.speed.nearby)")
    parser.add_argument("--exhaustive", action="store_true",
                        help="intrinsic map: nearest neighbours over every vertex instead of nearby patches")
    parser.add_argument("--output-rule", choices=OUTPUT_RULES, default="ib",
                        help="how the target's weights are made: ib (default here: the indicator basis alone, "
                             "whose stages the ratio to the eigensolves times) or the product's default, hybrid")
    parser.add_argument("--worker", choices=["pipeline", "baseline"], help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    warnings.filterwarnings("ignore", category=RuntimeWarning, module="trimesh")
    folder = Path(args.folder or Path(tempfile.gettempdir()) / "ib_addon_bench_speed")
    folder.mkdir(parents=True, exist_ok=True)
    if args.worker:
        size = args.sizes[0]
        out = folder / f"{args.worker}-{size}.json"
        if args.worker == "pipeline":
            worker_pipeline(size, folder, args.k, args.repeats, out, args.map, args.exhaustive, args.output_rule)
        else:
            worker_baseline(size, folder, args.k, out)
        return 0
    print(f"bench speed: k = {args.k}, 24 groups, {args.map} map, output rule {args.output_rule}, {os.cpu_count()} cores; "
          "medians over repeats below 20K vertices")
    for size in args.sizes:
        test_mesh(size, folder)
        repeats = args.repeats if size < 20_000 else 1
        ours = run_worker("pipeline", size, folder, args.k, repeats, args.map, args.exhaustive, args.output_rule)
        s = ours["seconds"]
        solves = s["spectrum_source"] + s["spectrum_target"]
        ib = s["basis"] + s["coefficients"] + s["transfer"]
        total = sum(s.values())
        print(f"\n{ours['vertices']} vertices, {ours['samples']} samples, q = {ours['basis_size']} atoms, "
              f"solver {ours['method']}, {repeats} run(s)")
        print("  seconds: " + ", ".join(f"{key} {value:.2f}" for key, value in s.items()) + f"; pair total {total:.2f}")
        print(f"  peak memory (pair): {ours['peak_mb']:.0f} MB; map {ours['map']}, "
              f"label agreement with the source groups {ours['label_agreement']:.3f}")
        print(f"  IB stages / two eigensolves (the basis beside the spectra, aimed at <= 0.10): {ib:.2f} / {solves:.2f} = {ib / solves:.3f}")
        if args.no_baseline or size > BASELINE_LIMIT:
            continue
        base = run_worker("baseline", size, folder, args.k, 1)
        quality = compare(size, folder, args.k, folder / f"pipeline-{size}.json", folder / f"baseline-{size}.json")
        print(f"  baseline eigsh: {base['seconds']:.2f} s, peak {base['peak_mb']:.0f} MB; "
              f"speed-up of the source spectrum {base['seconds'] / s['spectrum_source']:.2f}x")
        print(f"  IB stages / two baseline eigensolves (the source's, twice): {ib:.2f} / {2 * base['seconds']:.2f} "
              f"= {ib / (2 * base['seconds']):.3f}")
        print(f"  vs baseline: max relative eigenvalue error {quality['max_eigenvalue_error']:.2e}, "
              f"max principal angle {quality['max_angle_deg']:.2e} deg "
              f"(first k-10 in the baseline's k: {quality['max_angle_first_k_minus_10_deg']:.2e} deg; "
              f"lambda_k / lambda_k-1 = {quality['gap_k']:.4f})")
    return 0
