"""The evaluation of the paper's Section 5: ``python -m bench paper``.

Protocol (Section 5.3–5.4): N random pairs (M, N) of shapes with a known
point map (a folder of meshes sharing connectivity: the identity; or a
list of pairs with their point maps); on the source M of each pair, R
random region indicators (:mod:`bench.regions`); for each basis
dimension k, the ground-truth functional map ``C = Φ_Nᵀ A_N Π Φ_M`` (k × k;
2k × 2k for **std2**) and, for every competitor of
:mod:`bench.competitors` and the indicator basis,

- Table 1: the approximation error on M, eq. 14;
- Table 2: the transfer error on N against ``f ∘ π``, eq. 15;
- Table 3: the time to build the basis on M and carry it to N (geod, heat,
  ours), spectra and samples excluded (all three share them);
- Figure 7: the transfer error with ``k_M = 30`` and ``k_N`` growing, and
  each method's approximation error at ``k_M`` as the last point.

Errors are averaged over all pairs and regions (mean ± standard deviation
over the N·R values). The indicator basis uses the paper's parameters (5 %
samples, τ ∈ {0.001, 0.005, 0.01}, γ = 0.75, ρ = 0.75); geod and heat use
its samples. Everything random takes ``--seed``: the same command gives
the same tables (timings aside).

Work is shared where the mathematics allows: spectra are computed once per
shape (up to the largest k any method needs); pairs with the same source
are coded together, so a basis is built and its eq. 8 system factorised
once per source shape and k.
"""

from __future__ import annotations

import json
import sys
import time
from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ib_addon.cli_arguments import OneLineParser
from ib_addon.correspondence import active_p2p
from ib_addon.errors import InputError
from ib_addon.indicator_basis import IndicatorBasis
from ib_addon.io import load_mesh, load_p2p
from ib_addon.maps import functional_map_from_p2p
from ib_addon.metrics import relative_error
from ib_addon.settings import DEFAULT_GAMMA, DEFAULT_RHO, DEFAULT_SAMPLE_RATIO, DEFAULT_TAUS
from ib_addon.shape import Shape
from . import competitors as comp
from .regions import RADIUS_MAX, RADIUS_MIN, random_regions

#: Columns of Table 2, in the paper's order; Table 1 has all but p2p.
METHODS = ("std", "std2", "p2p", "prod", "geod (8)", "geod", "heat (8)", "heat", "ours (8)", "ours")
APPROXIMATING = tuple(m for m in METHODS if m != "p2p")
#: Methods of Figure 7 (std2 would need a 2·k_N target spectrum; see docs/benchmarks.md).
FIGURE_METHODS = ("std", "p2p", "prod", "geod (8)", "geod", "heat (8)", "heat", "ours (8)", "ours")
TIMED = ("geod", "heat", "ours")
MESH_SUFFIXES = (".obj", ".ply", ".off", ".stl")

# The paper's published numbers (FAUST, 10 pairs × 100 regions).
PAPER_DIMS = (10, 30, 50, 70, 90)
#: Table 1: (mean, std); std None where the paper gives none (heat: "close to 0.20 or greater").
#: geod at 70 is printed "0.18 ± 0.6", evidently 0.06.
PAPER_TABLE1 = {
    "std": [(0.70, 0.20), (0.45, 0.16), (0.37, 0.12), (0.34, 0.10), (0.32, 0.10)],
    "std2": [(0.55, 0.18), (0.35, 0.11), (0.31, 0.09), (0.28, 0.09), (0.26, 0.08)],
    "prod": [(0.52, 0.20), (0.32, 0.10), (0.27, 0.09), (0.29, 0.08), (0.35, 0.08)],
    "geod (8)": [(0.19, 0.06), (0.19, 0.06), (0.19, 0.06), (0.18, 0.05), (0.19, 0.07)],
    "geod": [(0.18, 0.06), (0.18, 0.06), (0.18, 0.06), (0.18, 0.06), (0.18, 0.06)],
    "heat (8)": [(0.72, None), (0.44, None), (0.39, None), (0.36, None), (0.36, None)],
    "heat": [(0.72, None), (0.43, None), (0.39, None), (0.38, None), (0.38, None)],
    "ours (8)": [(0.34, 0.17), (0.21, 0.08), (0.19, 0.07), (0.18, 0.06), (0.18, 0.07)],
    "ours": [(0.37, 0.19), (0.21, 0.09), (0.19, 0.08), (0.19, 0.07), (0.18, 0.06)],
}
#: Table 2: mean transfer error with the ground-truth map.
PAPER_TABLE2 = {
    "std": [0.70, 0.46, 0.38, 0.34, 0.32],
    "std2": [0.56, 0.36, 0.32, 0.29, 0.26],
    "p2p": [0.59, 0.27, 0.19, 0.15, 0.13],
    "prod": [0.57, 0.36, 0.31, 0.32, 0.37],
    "geod (8)": [4.04, 1.62, 0.95, 0.77, 0.73],
    "geod": [1.03, 0.61, 0.50, 0.50, 0.51],
    "heat (8)": [1.00, 0.92, 0.90, 0.85, 0.86],
    "heat": [1.09, 0.91, 0.95, 0.94, 1.02],
    "ours (8)": [0.53, 0.43, 0.31, 0.26, 0.25],
    "ours": [0.63, 0.36, 0.28, 0.25, 0.23],
}
#: Table 3: seconds to build the basis on both shapes of a pair (about 7K vertices).
PAPER_TABLE3 = {
    "geod": [30.72, 31.00, 30.74, 31.10, 30.71],
    "heat": [5.59, 5.82, 5.72, 6.01, 6.30],
    "ours": [0.26, 0.26, 0.26, 0.26, 0.26],
}


#: Pairs of the default run: fewer than the paper's 10, so that the default
#: run stays within 15 minutes on two cores (``--pairs 10`` is the full protocol).
DEFAULT_PAIRS = 3


@dataclass(frozen=True)
class Protocol:
    """What to measure; defaults are the paper's (Section 5) but for the number of pairs."""

    dims: tuple[int, ...] = PAPER_DIMS
    pairs: int = DEFAULT_PAIRS
    regions: int = 100
    seed: int = 0
    figure: bool = True
    figure_source_k: int = 30
    figure_target_ks: tuple[int, ...] = (30, 50, 70, 90, 120, 150, 200)
    taus: tuple[float, ...] = DEFAULT_TAUS
    gamma: float = DEFAULT_GAMMA
    sample_ratio: float = DEFAULT_SAMPLE_RATIO
    rho: float = DEFAULT_RHO
    icp_iterations: int = comp.ICP_ITERATIONS
    radius_range: tuple[float, float] = (RADIUS_MIN, RADIUS_MAX)

    def __post_init__(self):
        if not self.dims or min(self.dims) < 2:
            raise InputError(f"every dimension must be at least 2, got {list(self.dims)}")
        if self.pairs < 1 or self.regions < 1:
            raise InputError("the number of pairs and of regions must be at least 1")
        if self.figure and (self.figure_source_k < 2 or not self.figure_target_ks or min(self.figure_target_ks) < 2):
            raise InputError("figure dimensions must be at least 2")

    @property
    def source_ks(self) -> tuple[int, ...]:
        """Source dimensions to evaluate: the table's, plus Figure 7's k_M."""
        ks = set(self.dims) | ({self.figure_source_k} if self.figure else set())
        return tuple(sorted(ks))

    @property
    def spectrum_size(self) -> int:
        """Eigenpairs every shape needs: 2k for std2, Figure 7's largest k_N."""
        sizes = [2 * max(self.dims)]
        if self.figure:
            sizes += [max(self.figure_target_ks), self.figure_source_k]
        return max(sizes)


@dataclass
class PairSpec:
    """One evaluation pair: shape names and the point map (input vertices; None = identity)."""

    source: str
    target: str
    p2p: np.ndarray | None = None


@dataclass
class Tally:
    """Errors and timings as they come; lists of per-region error arrays."""

    approximation: dict = field(default_factory=lambda: defaultdict(lambda: defaultdict(list)))
    transfer: dict = field(default_factory=lambda: defaultdict(lambda: defaultdict(list)))
    figure: dict = field(default_factory=lambda: defaultdict(lambda: defaultdict(list)))
    figure_approximation: dict = field(default_factory=lambda: defaultdict(list))
    seconds: dict = field(default_factory=lambda: defaultdict(lambda: defaultdict(list)))


# -- collections and pairs ------------------------------------------------------


def builtin_collection() -> dict:
    """The bundled MakeHuman body at rest and in every pose of ``POSES``, one connectivity."""
    from .makehuman import load_body, posed_collection

    body = load_body()
    meshes = {"rest": (body.vertices, body.faces)}
    meshes.update({name: (vertices, body.faces) for name, vertices in posed_collection(body)})
    return meshes


def folder_collection(folder) -> dict:
    """Every mesh file of a folder (sorted by name), which must share one vertex count."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"not a folder: {folder}")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
    if len(files) < 2:
        raise InputError(f"the folder {folder} needs at least two meshes ({', '.join(MESH_SUFFIXES)})")
    meshes = {p.name: load_mesh(p) for p in files}
    counts = {len(v) for v, _ in meshes.values()}
    if len(counts) != 1:
        raise InputError(f"the meshes of {folder} do not share one vertex count (identity ground truth): {sorted(counts)}")
    return meshes


def random_pairs(names, count: int, seed: int) -> list[PairSpec]:
    """``count`` distinct ordered pairs (source ≠ target) drawn without replacement, identity maps.

    The first ``count`` of one seeded shuffle of all pairs, so a larger count
    extends a smaller one's pairs.
    """
    names = list(names)
    every = [(s, t) for s in names for t in names if s != t]
    order = np.random.default_rng(seed).permutation(len(every))
    return [PairSpec(*every[i]) for i in order[:count]]


def pairs_file_collection(path) -> tuple[dict, list[PairSpec]]:
    """Pairs listed in a text file, one per line: ``SOURCE TARGET [P2P.npy]``.

    Paths are relative to the file; ``#`` starts a comment; without a point
    map the ground truth is the identity. The point map gives, for each
    target vertex, its source vertex.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"pairs file not found: {path}")
    meshes, pairs = {}, []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        if len(words) not in (2, 3):
            raise InputError(f"{path}:{number}: expected 'SOURCE TARGET [P2P.npy]', got {line!r}")
        files = [path.parent / w for w in words]
        for mesh in files[:2]:
            if str(mesh) not in meshes:
                meshes[str(mesh)] = load_mesh(mesh)
        p2p = load_p2p(files[2]) if len(words) == 3 else None
        pairs.append(PairSpec(str(files[0]), str(files[1]), p2p))
    if not pairs:
        raise InputError(f"the pairs file {path} lists no pairs")
    return meshes, pairs


# -- the evaluation ---------------------------------------------------------------


def log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


class Clock:
    """Wall-clock seconds of a block: ``with Clock() as c: ...; c.seconds``."""

    def __enter__(self):
        self.start = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self.start


@dataclass
class PairWork:
    """A pair ready to evaluate: target shape, active point map, its regions' columns."""

    spec: PairSpec
    target: Shape
    p2p: np.ndarray
    columns: slice


def errors(reference: np.ndarray, estimate: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Eq. 14 / 15 per column (mass-weighted relative squared error)."""
    return relative_error(reference, estimate, mass)


def evaluate_source(source: Shape, works: list[PairWork], functions: np.ndarray, protocol: Protocol, tally: Tally) -> None:
    """All methods for one source shape and the pairs that share it (see module docstring)."""
    mass_m = source.mass
    big = source.spectrum(protocol.spectrum_size)
    samples = source.farthest_point_samples(protocol.sample_ratio, protocol.seed)
    with Clock() as geod_clock:
        geod = comp.Dictionary(comp.geodesic_ball_atoms(source.graph, samples, comp.geodesic_radii(source.graph, samples)))
    rules = {"(8)": "lstsq", "": "sparse"}
    geod_alpha = {r: geod.coefficients(mass_m, functions, m, protocol.rho) for r, m in rules.items()}
    geod_approx = {r: geod.atoms @ a for r, a in geod_alpha.items()}

    for k in protocol.source_ks:
        in_table = k in protocol.dims
        in_figure = protocol.figure and k == protocol.figure_source_k
        log(f"  k = {k}")
        phi_m, lam_m = big.eigenvectors[:, :k], big.eigenvalues[:k]
        pairs = comp.product_pairs(k)
        prod_alpha = comp.mass_least_squares(comp.product_dictionary(phi_m, pairs), mass_m, functions)
        with Clock() as heat_clock:
            heat = comp.Dictionary(comp.heat_atoms(lam_m, phi_m, samples, comp.heat_scales(lam_m), protocol.gamma))
        heat_alpha = {r: heat.coefficients(mass_m, functions, m, protocol.rho) for r, m in rules.items()}
        with Clock() as ours_clock:
            ours = IndicatorBasis.build(source, k, protocol.taus, protocol.gamma, protocol.sample_ratio, protocol.seed, samples=samples)
        with Clock() as geod_projection:
            geod_f = comp.fourier_coefficients(geod.atoms, phi_m, mass_m)
        with Clock() as heat_projection:
            heat_f = comp.fourier_coefficients(heat.atoms, phi_m, mass_m)
        inputs = source.to_input(functions)
        ours_alpha = {r: ours.encode(inputs, method=m, rho=protocol.rho) for r, m in rules.items()}

        approximations = {
            "std": comp.std_approximation(phi_m, mass_m, functions),
            "std2": comp.std_approximation(big.eigenvectors[:, : 2 * k], mass_m, functions),
            "prod": comp.product_dictionary(phi_m, pairs) @ prod_alpha,
        }
        for r in rules:
            approximations[f"geod {r}".strip()] = geod_approx[r]
            approximations[f"heat {r}".strip()] = heat.atoms @ heat_alpha[r]
            approximations[f"ours {r}".strip()] = ours.matrix @ ours_alpha[r]
        for method, approx in approximations.items():
            e = errors(functions, approx, mass_m)
            if in_table:
                tally.approximation[method][k].append(e)
            if in_figure:
                tally.figure_approximation[method].append(e)

        for work in works:
            f, phi_n, mass_n = functions[:, work.columns], work.target.spectrum(protocol.spectrum_size).eigenvectors, work.target.mass
            truth = f[work.p2p]
            cols = work.columns
            target_ks = ([k] if in_table else []) + (list(protocol.figure_target_ks) if in_figure else [])
            for k_n in dict.fromkeys(target_ks):
                C = functional_map_from_p2p(phi_n[:, :k_n], mass_n, phi_m, work.p2p)
                table = in_table and k_n == k
                out = {
                    "std": comp.std_transfer(phi_m, mass_m, phi_n, C, f),
                    "p2p": comp.p2p_transfer(f, comp.icp_point_map(C, phi_m, phi_n, protocol.icp_iterations)),
                    "prod": comp.product_dictionary(phi_n[:, :k_n] @ C, pairs) @ prod_alpha[:, cols],
                }
                with Clock() as c:
                    ours_n = ours.transfer(work.target, C)
                seconds = {"ours": ours_clock.seconds + c.seconds}
                with Clock() as geod_transfer:
                    geod_c = C @ geod_f
                    geod_n = comp.transferred_atoms(phi_n, geod_c, protocol.gamma) if table else None
                with Clock() as heat_transfer:
                    heat_c = C @ heat_f
                    heat_n = comp.transferred_atoms(phi_n, heat_c, protocol.gamma) if table else None
                for r in rules:
                    out[f"ours {r}".strip()] = ours_n.matrix @ ours_alpha[r][:, cols]
                if table:
                    C2 = functional_map_from_p2p(phi_n[:, : 2 * k], mass_n, big.eigenvectors[:, : 2 * k], work.p2p)
                    out["std2"] = comp.std_transfer(big.eigenvectors, mass_m, phi_n, C2, f)
                    seconds["geod"] = geod_clock.seconds + geod_projection.seconds + geod_transfer.seconds
                    seconds["heat"] = heat_clock.seconds + heat_projection.seconds + heat_transfer.seconds
                    for r in rules:
                        out[f"geod {r}".strip()] = geod_n @ geod_alpha[r][:, cols]
                        out[f"heat {r}".strip()] = heat_n @ heat_alpha[r][:, cols]
                    for method, estimate in out.items():
                        tally.transfer[method][k].append(errors(truth, estimate, mass_n))
                    for method, s in seconds.items():
                        tally.seconds[method][k].append(s)
                if in_figure and k_n in protocol.figure_target_ks:
                    # Figure 7 is "without saturation": the geod and heat atoms stay smooth.
                    for r in rules:
                        out[f"geod {r}".strip()] = comp.smooth_transfer(phi_n, geod_c, geod_alpha[r][:, cols])
                        out[f"heat {r}".strip()] = comp.smooth_transfer(phi_n, heat_c, heat_alpha[r][:, cols])
                    for method in FIGURE_METHODS:
                        tally.figure[method][k_n].append(errors(truth, out[method], mass_n))


def run(meshes: dict, pairs: list[PairSpec], protocol: Protocol) -> dict:
    """Evaluate ``pairs`` of ``meshes`` (name → (vertices, faces)); returns the results (see :func:`summarise`)."""
    start = time.perf_counter()
    shapes: dict[str, Shape] = {}

    def shape(name: str) -> Shape:
        if name not in shapes:
            vertices, faces = meshes[name]
            shapes[name] = Shape(vertices, faces, name=name)
            with Clock() as c:
                shapes[name].spectrum(protocol.spectrum_size)
            log(f"spectrum of {name}: {protocol.spectrum_size} eigenpairs in {c.seconds:.1f} s")
        return shapes[name]

    by_source: dict[str, list[int]] = defaultdict(list)
    for index, spec in enumerate(pairs):
        by_source[spec.source].append(index)
    tally = Tally()
    region_log = []
    for source_name, indices in by_source.items():
        source = shape(source_name)
        blocks, works, offset = [], [], 0
        for index in indices:
            spec = pairs[index]
            target = shape(spec.target)
            p2p_input = np.arange(target.input_vertex_count) if spec.p2p is None else spec.p2p
            if spec.p2p is None and target.input_vertex_count != source.input_vertex_count:
                raise InputError(f"{spec.source} and {spec.target} differ in vertex count; give a point map")
            regions = random_regions(source, protocol.regions, (protocol.seed, index), protocol.radius_range)
            region_log.append({"pair": index, "area": (source.mass @ regions.indicators).tolist(), "radii": regions.radii.tolist()})
            blocks.append(regions.indicators)
            works.append(PairWork(spec, target, active_p2p(source, target, p2p_input), slice(offset, offset + protocol.regions)))
            offset += protocol.regions
        log(f"source {source_name}: {len(indices)} pair(s)")
        evaluate_source(source, works, np.hstack(blocks), protocol, tally)
    results = summarise(tally, protocol)
    results["pairs"] = [{"source": p.source, "target": p.target, "point_map": "identity" if p.p2p is None else "given"} for p in pairs]
    results["vertices"] = {name: s.vertex_count for name, s in shapes.items()}
    results["region_area_share"] = summary_of(np.concatenate([r["area"] for r in region_log]))
    results["seconds_total"] = time.perf_counter() - start
    return results


def summary_of(values) -> dict:
    values = np.asarray(values, dtype=np.float64)
    return {"mean": float(values.mean()), "std": float(values.std()), "min": float(values.min()), "max": float(values.max())}


def summarise(tally: Tally, protocol: Protocol) -> dict:
    """Mean ± std of every error list, mean seconds, and the protocol, as plain JSON-ready data."""

    def stats(groups):
        return {str(k): summary_of(np.concatenate(v)) for k, v in sorted(groups.items())}

    return {
        "protocol": asdict(protocol),
        "table1": {m: stats(tally.approximation[m]) for m in APPROXIMATING if m in tally.approximation},
        "table2": {m: stats(tally.transfer[m]) for m in METHODS if m in tally.transfer},
        "table3": {m: {str(k): float(np.mean(v)) for k, v in sorted(tally.seconds[m].items())} for m in TIMED if m in tally.seconds},
        "figure7": {
            m: {str(k): summary_of(np.concatenate(v))["mean"] for k, v in sorted(tally.figure[m].items())} for m in FIGURE_METHODS if m in tally.figure
        },
        "figure7_approximation": {m: summary_of(np.concatenate(v))["mean"] for m, v in tally.figure_approximation.items()},
    }


# -- reports ------------------------------------------------------------------------


def _row(cells) -> str:
    return "| " + " | ".join(cells) + " |"


def _table(header, rows) -> list[str]:
    return [_row(header), _row(["---"] * len(header))] + [_row(r) for r in rows]


def _bold_best(cells: list[str], values: list[float]) -> list[str]:
    finite = [v for v in values if v is not None and np.isfinite(v)]
    if not finite:
        return cells
    best = min(finite)
    return [f"**{c}**" if v is not None and v == best else c for c, v in zip(cells, values)]


def markdown(results: dict) -> str:
    """Tables 1–3 and Figure 7's numbers, ours beside the paper's."""
    protocol = results["protocol"]
    dims = [str(d) for d in protocol["dims"]]
    n_pairs, n_regions = len(results["pairs"]), protocol["regions"]
    lines = [
        f"Pairs: {n_pairs}, regions per pair: {n_regions}, seed {protocol['seed']}; "
        f"region area share {results['region_area_share']['mean']:.3f} on average "
        f"({results['region_area_share']['min']:.3f}–{results['region_area_share']['max']:.3f}). "
        f"Total {results['seconds_total']:.0f} s.",
        "",
        "### Table 1: approximation error (eq. 14), mean ± std",
        "",
    ]
    t1 = results["table1"]
    methods = [m for m in APPROXIMATING if m in t1]
    rows = []
    for d in dims:
        values = [t1[m][d]["mean"] for m in methods]
        cells = [f"{t1[m][d]['mean']:.2f} ± {t1[m][d]['std']:.2f}" for m in methods]
        rows.append([d] + _bold_best(cells, values))
    lines += _table(["dim"] + methods, rows)
    lines += ["", "Paper (FAUST):", ""]
    rows = []
    for i, d in enumerate(PAPER_DIMS):
        cells = [f"{PAPER_TABLE1[m][i][0]:.2f}" + (f" ± {PAPER_TABLE1[m][i][1]:.2f}" if PAPER_TABLE1[m][i][1] is not None else "") for m in methods]
        rows.append([str(d)] + _bold_best(cells, [PAPER_TABLE1[m][i][0] for m in methods]))
    lines += _table(["dim"] + methods, rows)

    lines += ["", "### Table 2: transfer error (eq. 15) with the ground-truth map, mean", ""]
    t2 = results["table2"]
    methods = [m for m in METHODS if m in t2]
    rows = []
    for d in dims:
        values = [t2[m][d]["mean"] for m in methods]
        rows.append([f"{d} × {d}"] + _bold_best([f"{v:.2f}" for v in values], values))
    lines += _table(["dim"] + methods, rows)
    lines += ["", "Standard deviations:", ""]
    lines += _table(["dim"] + methods, [[f"{d} × {d}"] + [f"{t2[m][d]['std']:.2f}" for m in methods] for d in dims])
    lines += ["", "Paper (FAUST):", ""]
    rows = []
    for i, d in enumerate(PAPER_DIMS):
        values = [PAPER_TABLE2[m][i] for m in methods]
        rows.append([f"{d} × {d}"] + _bold_best([f"{v:.2f}" for v in values], values))
    lines += _table(["dim"] + methods, rows)

    t3 = results["table3"]
    if t3:
        lines += ["", "### Table 3: seconds to build the basis on both shapes of a pair (spectra and samples excluded)", ""]
        vertices = np.mean(list(results["vertices"].values()))
        lines += _table(["method"] + [f"{d} × {d}" for d in dims], [[m] + [f"{t3[m][d]:.2f}" for d in dims] for m in TIMED if m in t3])
        lines += ["", f"Ours: {vertices:.0f} vertices per shape on average. Paper (about 7K vertices):", ""]
        lines += _table(["method"] + [f"{d} × {d}" for d in PAPER_DIMS], [[m] + [f"{v:.2f}" for v in PAPER_TABLE3[m]] for m in TIMED])

    f7 = results["figure7"]
    if f7:
        ks = [str(k) for k in protocol["figure_target_ks"]]
        lines += ["", f"### Figure 7: transfer error, k_M = {protocol['figure_source_k']}, k_N growing; last column: approximation error", ""]
        approx = results["figure7_approximation"]
        rows = [[m] + [f"{f7[m][k]:.2f}" for k in ks] + [f"{approx[m]:.2f}" if m in approx else "–"] for m in FIGURE_METHODS if m in f7]
        lines += _table(["method"] + [f"k_N = {k}" for k in ks] + ["approx"], rows)
    return "\n".join(lines) + "\n"


def plot_figure7(results: dict, path) -> None:
    """Figure 7 as a PNG: one curve per method, the approximation error as the last point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    protocol = results["protocol"]
    ks = [str(k) for k in protocol["figure_target_ks"]]
    x = np.arange(len(ks) + 1)
    fig, ax = plt.subplots(figsize=(9, 4.8))
    for method, curve in results["figure7"].items():
        values = [curve[k] for k in ks]
        line = ax.plot(x[:-1], values, marker="o", label=method)[0]
        if method in results["figure7_approximation"]:
            ax.plot([x[-2], x[-1]], [values[-1], results["figure7_approximation"][method]], ls=":", color=line.get_color())
            ax.plot([x[-1]], [results["figure7_approximation"][method]], marker="s", color=line.get_color())
    ax.set_xticks(x, ks + ["approx"])
    ax.set_xlabel(f"k_N (k_M = {protocol['figure_source_k']})")
    ax.set_ylabel("relative transfer error (eq. 15)")
    ax.set_ylim(0, min(1.5, ax.get_ylim()[1]))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# -- command line ---------------------------------------------------------------------


def build_parser() -> OneLineParser:
    parser = OneLineParser(prog="python -m bench paper", description=__doc__.split("\n\n")[0])
    data = parser.add_mutually_exclusive_group()
    data.add_argument("--folder", help="folder of meshes sharing connectivity (ground truth: identity); default: the bundled posed human")
    data.add_argument("--pairs-file", help="text file, one pair per line: SOURCE TARGET [P2P.npy] (paths relative to it)")
    parser.add_argument("--pairs", type=int, default=Protocol.pairs, help="random pairs drawn from the folder (default %(default)s; the paper: 10)")
    parser.add_argument("--regions", type=int, default=Protocol.regions, help="random regions per pair (default %(default)s)")
    parser.add_argument("--dims", type=int, nargs="+", default=list(Protocol.dims), help="basis dimensions k")
    parser.add_argument("--seed", type=int, default=Protocol.seed)
    parser.add_argument("--no-figure", action="store_true", help="skip Figure 7")
    parser.add_argument("--figure-k-source", type=int, default=Protocol.figure_source_k)
    parser.add_argument("--figure-k-target", type=int, nargs="+", default=list(Protocol.figure_target_ks))
    parser.add_argument("--icp", type=int, default=Protocol.icp_iterations, help="ICP iterations of p2p")
    parser.add_argument("--out", default="bench-paper", help="output folder for paper.md, paper.json, figure7.png")
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    protocol = Protocol(
        dims=tuple(args.dims),
        pairs=args.pairs,
        regions=args.regions,
        seed=args.seed,
        figure=not args.no_figure,
        figure_source_k=args.figure_k_source,
        figure_target_ks=tuple(args.figure_k_target),
        icp_iterations=args.icp,
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.pairs_file:
        meshes, pairs = pairs_file_collection(args.pairs_file)
    else:
        meshes = folder_collection(args.folder) if args.folder else builtin_collection()
        pairs = random_pairs(sorted(meshes), protocol.pairs, protocol.seed)
    results = run(meshes, pairs, protocol)
    text = markdown(results)
    (out / "paper.md").write_text(text)
    (out / "paper.json").write_text(json.dumps(results, indent=1))
    if results["figure7"]:
        plot_figure7(results, out / "figure7.png")
    print(text)
    log(f"wrote {out / 'paper.md'}, {out / 'paper.json'}" + (f", {out / 'figure7.png'}" if results["figure7"] else ""))
    return 0
