"""``python -m bench bodies``: the automatic map on bodies it has never seen, beside pyFM.

``python -m bench bodies [--quick] [--no-pyfm] [--no-landmarks] [--no-speed] [--speed-only] [--sizes N ...] [--repeats N] [--families F ...] [--polish-size K] [--extrinsic-refinement MODE] [--out FILE.json]``

Twenty subjects are blended from MakeHuman's macro targets
(:mod:`~bench.subjects`: child to old, thin to heavy, weak to
strong, female to male, short to tall), posed by linear blend skinning with
their own joints, and paired in five families
(:mod:`~bench.body_pairs`): ``pose`` (a subject at rest → posed),
``subject`` (the bundled body → another subject posed), ``remeshed``
(decimated, voxel, isotropic), ``partial`` (a hole, a missing hand,
scan-like noise) and ``nonrest`` (a subject in one pose → another subject
in another pose). Every target's vertex order is shuffled.

**Ours** runs end to end through the command line, as a user runs it: a
fresh ``python -m ib_addon transfer SOURCE.obj TARGET.obj --groups
parts.npz --out out.npz --report report.json`` per pair (mesh files
written beforehand; the seconds are the subprocess's wall clock, spectra,
map, basis and output included), without landmarks (the automatic map)
and with the five landmark pairs head top, hand tips and heels
(``--landmarks``). **pyFM** (``pyfmaps``, the ``bench`` extra; left out when
it is not installed) runs in this process on the same pairs with its
quick-start recipe: area-normalised, centred meshes, WKS descriptors
(``subsample_step=2``), ``fit(K=30, w_descr=1, w_lap=0.1, w_dcomm=1,
w_orient=1)``, ZoomOut (``nit=16, step=5``) and the point map; with
landmarks, the same pairs passed to ``preprocess``. Its seconds cover the
whole recipe, from the arrays to the point map.

The **score** is the share of target vertices whose strongest transferred
body part is right (19 parts: head, neck, chest, abdomen, pelvis, and
upper arm, forearm, hand, thigh, shin, foot, toes of each side, from the
bundled skin weights by dominant summed weight; for pyFM the part of the
source vertex its point map picks). A result is **mirrored** when more than
a quarter of the sided parts' vertices land on the same part of the other
side; the benchmark records whether such a run carried a warning.

The **point map** (ours through ``--p2p-out``, pyFM's own) is scored apart
(:class:`PointMapFigures`): the share of target vertices matched into
their true part, the distance on the source between the matched and the
true vertex (median and 90th percentile, mm), and the share of the wrong
vertices lying within ``BOUNDARY_BAND_MM`` of a true part boundary. It
tells a map that shifts the boundaries from one that sends regions astray,
and the map's own errors from those of the transfer through it.

With the ``speed`` section (full mode, ``--no-speed`` skips it) the same
comparison runs on pairs of about 7K, 13K and 53K vertices (the body's
vertex clusters, itself, its Loop subdivision), ``--repeats`` times each;
the speed summary gives each pair's median seconds and the median of
ours / pyFM taken run by run.

Timings depend on the machine's load: ours and pyFM run interleaved in one
run, and the summary gives medians and their ratio. The package's bytecode
is written first (:func:`~bench.paths.compile_package`), as an installed
package has it.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import makehuman
from .body_pairs import EXTRA_FAMILIES, FAMILIES, Pair, make_pair, pair_plan, sized_pair
from .paths import REPOSITORY, compile_package

#: Share of the sided parts' vertices sent to the other side beyond which a result counts as mirrored.
MIRRORED_SHARE = 0.25
#: The speed pairs: vertex count and (source, target) of each. The last has both bodies posed, as registered
#: scans of people in several poses are; its source is not symmetric (the scene's axes come from the sitting
#: target, :func:`ib_addon.correspondence.scene_axes.shared_frame`). Each pair's seed is its place among the pairs run.
SPEED_PAIRS = (
    (7000, ("base", None), ("man_heavy", "walking")),
    (13380, ("base", None), ("old_woman", "arms_up")),
    (50000, ("base", None), ("boy_teen", "sitting")),
    (7000, ("boy_teen", "walking"), ("man_athlete", "sitting")),
)


@dataclass
class Run:
    """One method on one pair."""

    method: str
    accuracy: float
    seconds: float
    mirrored_share: float
    mirrored_parts: list[str]
    warnings: list[str] = field(default_factory=list)
    stages: dict = field(default_factory=dict)
    map_mode: str = ""
    status: int = 0
    map_figures: dict = field(default_factory=dict)  # the report's direction, automatic landmarks, orientation, sides
    point_map: "PointMapFigures | None" = None  # the point map itself against the truth

    @property
    def mirrored(self) -> bool:
        return self.mirrored_share > MIRRORED_SHARE

    @property
    def mirror_warned(self) -> bool:
        """Whether the run carried the left/right warning (``ib_addon.correspondence.side_warnings.side_warning``)."""
        return any("mirrored" in w or "left and right look swapped" in w for w in self.warnings)


@dataclass
class PointMapFigures:
    """The point map against the truth: what the transfer of the parts starts from.

    ``accuracy``: share of target vertices whose matched source vertex lies
    in the vertex's true part (the score a transfer through the map alone
    would get); ``error_median_mm`` / ``error_p90_mm``: distance on the
    source between each target vertex's matched source vertex and its true
    one, ``|x_{p2p(y)} − x_{truth(y)}|``, in mm; ``wrong_near_boundary``:
    share of the target vertices with a wrong part whose geodesic distance
    (on the target) to the nearest true part boundary is at most
    ``BOUNDARY_BAND_MM`` (a shift of the boundaries, not a misplaced region).
    """

    accuracy: float
    error_median_mm: float
    error_p90_mm: float
    wrong_near_boundary: float


#: Width of the band about the true part boundaries of :class:`PointMapFigures` (mm).
BOUNDARY_BAND_MM = 10.0


@dataclass
class PairResult:
    family: str
    name: str
    source_vertices: int
    target_vertices: int
    runs: dict[str, Run]


def sided_counterparts() -> np.ndarray:
    """For each part index, the index of the same part on the other side (itself for central parts)."""
    names = makehuman.part_names()
    other = {".L": ".R", ".R": ".L"}
    return np.array([names.index(n[:-2] + other[n[-2:]]) if n[-2:] in other else i for i, n in enumerate(names)])


def mirror_figures(predicted: np.ndarray, truth: np.ndarray) -> tuple[float, list[str]]:
    """Share of the sided parts' target vertices labelled as the other side's same part, and the parts
    more than half of whose vertices went there."""
    names = makehuman.part_names()
    counterpart = sided_counterparts()
    sided = counterpart[truth] != truth
    swapped = predicted == counterpart[truth]
    share = float(swapped[sided].mean()) if sided.any() else 0.0
    parts = [names[p] for p in np.unique(truth[sided]) if swapped[truth == p].mean() > 0.5]
    return share, parts


def scored(method: str, predicted: np.ndarray, truth: np.ndarray, seconds: float, **extra) -> Run:
    """A :class:`Run` from predicted and true part labels."""
    share, parts = mirror_figures(predicted, truth)
    return Run(method, float(np.mean(predicted == truth)), seconds, share, parts, **extra)


def boundary_distance(vertices: np.ndarray, faces: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Per vertex, the edge-graph geodesic distance to the nearest vertex with a neighbour of another label
    (0 on the boundary itself; inf in a piece without one), in the vertices' units."""
    from scipy.sparse.csgraph import dijkstra

    from .body_pairs import edge_graph

    graph = edge_graph(vertices, faces)
    edges = graph.tocoo()
    border = np.unique(edges.row[labels[edges.row] != labels[edges.col]])
    if border.size == 0:
        return np.full(len(vertices), np.inf)
    return dijkstra(graph, directed=False, indices=border, min_only=True)


def point_map_figures(pair: Pair, p2p: np.ndarray, predicted: np.ndarray) -> PointMapFigures:
    """:class:`PointMapFigures` of the point map ``p2p`` (source vertex of each target vertex) and of the
    transferred parts ``predicted`` (for the vertices with a wrong part)."""
    p2p = np.asarray(p2p, dtype=np.int64)
    error = 1000.0 * np.linalg.norm(pair.source_vertices[p2p] - pair.source_vertices[pair.truth], axis=1)
    wrong = predicted != pair.target_labels
    near = boundary_distance(pair.target_vertices, pair.target_faces, pair.target_labels) * 1000.0 <= BOUNDARY_BAND_MM
    return PointMapFigures(
        accuracy=round(float(np.mean(pair.source_labels[p2p] == pair.target_labels)), 4),
        error_median_mm=round(float(np.median(error)), 1),
        error_p90_mm=round(float(np.percentile(error, 90)), 1),
        wrong_near_boundary=round(float(near[wrong].mean()), 3) if wrong.any() else 1.0,
    )


def write_inputs(pair: Pair, folder: Path) -> None:
    """The pair's meshes (OBJ), the source's part groups (npz) and landmark file, as a user would have them."""
    makehuman.write_obj(folder / "source.obj", pair.source_vertices, pair.source_faces)
    makehuman.write_obj(folder / "target.obj", pair.target_vertices, pair.target_faces)
    names = makehuman.part_names()
    groups = {name: (pair.source_labels == j).astype(np.float64) for j, name in enumerate(names)}
    np.savez(folder / "parts.npz", **groups)
    (folder / "landmarks.txt").write_text("".join(f"{s} {t}\n" for s, t in pair.landmarks))


def run_ours(pair: Pair, folder: Path, with_landmarks: bool, extra: tuple[str, ...] = ()) -> Run:
    """``python -m ib_addon transfer`` on the written pair, timed as a subprocess; scored from its output."""
    command = [sys.executable, "-m", "ib_addon", "transfer", str(folder / "source.obj"), str(folder / "target.obj"),
               "--groups", str(folder / "parts.npz"), "--out", str(folder / "out.npz"), "--report",
               str(folder / "report.json"), "--p2p-out", str(folder / "p2p.npy"), *extra]
    if with_landmarks:
        command += ["--landmarks", str(folder / "landmarks.txt")]
    for stale in ("out.npz", "report.json", "p2p.npy"):
        (folder / stale).unlink(missing_ok=True)
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=REPOSITORY)  # this checkout's ib_addon
    seconds = time.perf_counter() - start
    method = "ours + 5 lm" if with_landmarks else "ours"
    if done.returncode != 0:
        print(f"  {method} failed ({done.returncode}): {done.stderr.strip()[-300:]}", flush=True)
        return Run(method, 0.0, seconds, 0.0, [], [done.stderr.strip()[-300:]], status=done.returncode)
    names = makehuman.part_names()
    with np.load(folder / "out.npz") as data:
        weights = np.stack([data[name] for name in names], axis=1)
    report = json.loads((folder / "report.json").read_text())
    predicted = np.where(weights.max(axis=1) > 0, np.argmax(weights, axis=1), -1)
    quality = report.get("map", {})
    figures = {key: quality[key] for key in ("direction", "automatic_landmarks", "orientation", "coverage") if key in quality}
    figures["sides"] = report.get("sides")
    point_map = point_map_figures(pair, np.load(folder / "p2p.npy"), predicted)
    return scored(method, predicted, pair.target_labels, seconds, warnings=report.get("warnings", []),
                  stages=report.get("seconds", {}), map_mode=quality.get("mode", ""), map_figures=figures,
                  point_map=point_map)


def pyfm_available() -> bool:
    try:
        import pyFM.functional  # noqa: F401
    except ImportError:
        return False
    return True


def run_pyfm(pair: Pair, with_landmarks: bool) -> Run:
    """pyFM's quick-start recipe (module docstring) on the pair, timed in this process."""
    import warnings

    from pyFM.functional import FunctionalMapping
    from pyFM.mesh import TriMesh

    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        source = TriMesh(pair.source_vertices, pair.source_faces, area_normalize=True, center=True)
        target = TriMesh(pair.target_vertices, pair.target_faces, area_normalize=True, center=True)
        model = FunctionalMapping(source, target)
        landmarks = np.asarray(pair.landmarks) if with_landmarks else None
        model.preprocess(descr_type="WKS", subsample_step=2, landmarks=landmarks, verbose=False)
        model.fit(K=30, w_descr=1e0, w_lap=1e-1, w_dcomm=1e0, w_orient=1e0, verbose=False)
        refined = model.zoomout_refine(nit=16, step=5)
        p2p = model.get_p2p(refined)
    seconds = time.perf_counter() - start
    predicted = pair.source_labels[p2p]
    return scored("pyFM + 5 lm" if with_landmarks else "pyFM", predicted, pair.target_labels, seconds,
                  point_map=point_map_figures(pair, p2p, predicted))


def measure(pair: Pair, folder: Path, use_pyfm: bool, use_landmarks: bool, pyfm_landmarks: bool = False,
            ours_options: tuple[str, ...] = ()) -> PairResult:
    """Every method on one pair, ours and pyFM in turn: without landmarks, then ours (and with
    ``pyfm_landmarks`` pyFM) with the five landmark pairs; ``ours_options`` go to our command line."""
    write_inputs(pair, folder)
    runs = {}
    plans = [False] + ([True] if use_landmarks and len(pair.landmarks) else [])
    for with_landmarks in plans:
        methods = [run_ours(pair, folder, with_landmarks, ours_options)]
        if use_pyfm and (not with_landmarks or pyfm_landmarks):
            methods.append(run_pyfm(pair, with_landmarks))
        for run in methods:
            runs[run.method] = run
    return PairResult(pair.family, pair.name, len(pair.source_vertices), len(pair.target_vertices), runs)


def print_pair(result: PairResult) -> None:
    cells = []
    for run in result.runs.values():
        flag = " MIRRORED" + (" (warned)" if run.mirror_warned else " (silent)") if run.mirrored else ""
        cells.append(f"{run.method} {run.accuracy:.3f} {run.seconds:5.1f}s{flag}")
        if run.point_map is not None:
            f = run.point_map
            cells[-1] += (f" (map {f.accuracy:.3f}, error {f.error_median_mm:.0f}/{f.error_p90_mm:.0f} mm,"
                          f" {100 * f.wrong_near_boundary:.0f}% of the wrong near a boundary)")
    print(f"{result.family:9s} {result.name:60s} " + " | ".join(cells), flush=True)


def family_summary(results: list[PairResult]) -> dict:
    """Per family and method: mean and minimum score, median seconds, mirrored counts, the weakest pair."""
    summary: dict = {}
    for family in sorted({r.family for r in results}, key=lambda f: (FAMILIES + EXTRA_FAMILIES + ("speed",)).index(f)):
        rows = [r for r in results if r.family == family]
        methods = {m for r in rows for m in r.runs}
        summary[family] = {}
        for method in sorted(methods):
            runs = [(r, r.runs[method]) for r in rows if method in r.runs]
            weakest = min(runs, key=lambda item: item[1].accuracy)
            summary[family][method] = {
                "pairs": len(runs),
                "mean_accuracy": round(float(np.mean([run.accuracy for _, run in runs])), 4),
                "min_accuracy": round(weakest[1].accuracy, 4),
                "weakest_pair": weakest[0].name,
                "median_seconds": round(float(np.median([run.seconds for _, run in runs])), 2),
                **point_map_means([run for _, run in runs]),
                "mirrored": sum(run.mirrored for _, run in runs),
                "mirrored_silent": sum(run.mirrored and not run.mirror_warned for _, run in runs),
            }
    return summary


def point_map_means(runs: list[Run]) -> dict:
    """Means of the runs' :class:`PointMapFigures` (empty when they have none: a failed run)."""
    figures = [run.point_map for run in runs if run.point_map is not None]
    if not figures:
        return {}
    return {
        "mean_map_accuracy": round(float(np.mean([f.accuracy for f in figures])), 4),
        "mean_map_error_median_mm": round(float(np.mean([f.error_median_mm for f in figures])), 1),
        "mean_wrong_near_boundary": round(float(np.mean([f.wrong_near_boundary for f in figures])), 3),
    }


def overall(results: list[PairResult]) -> dict:
    """Across the families but speed: mean score per method, median seconds and ours over pyFM."""
    rows = [r for r in results if r.family != "speed"]
    methods = sorted({m for r in rows for m in r.runs})
    figures = {}
    for method in methods:
        runs = [r.runs[method] for r in rows if method in r.runs]
        figures[method] = {
            "pairs": len(runs),
            "mean_accuracy": round(float(np.mean([run.accuracy for run in runs])), 4),
            "median_seconds": round(float(np.median([run.seconds for run in runs])), 2),
            **point_map_means(runs),
            "mirrored": sum(run.mirrored for run in runs),
            "mirrored_silent": sum(run.mirrored and not run.mirror_warned for run in runs),
        }
    if "ours" in figures and "pyFM" in figures:
        figures["seconds_ours_over_pyfm"] = round(figures["ours"]["median_seconds"] / figures["pyFM"]["median_seconds"], 2)
    return figures


def speed_summary(results: list[PairResult]) -> dict:
    """Per speed pair (by name): runs, median seconds of ours and of pyFM with their ranges, and the median and
    range of ours / pyFM taken run by run (each run has both, one after the other, so a drift of the machine's
    speed between runs does not enter the ratio). In the order of the pairs' vertex counts."""
    figures = {}
    speed = [r for r in results if r.family == "speed"]
    names = list(dict.fromkeys(r.name for r in speed))  # in the order first run, then by vertex count
    for name in sorted(names, key=lambda n: min(r.target_vertices for r in speed if r.name == n)):
        rows = [r for r in speed if r.name == name]
        entry = {"runs": len(rows), "target_vertices": rows[0].target_vertices}
        for method in ("ours", "pyFM"):
            seconds = [r.runs[method].seconds for r in rows if method in r.runs]
            if seconds:
                entry[method] = {"median_seconds": round(float(np.median(seconds)), 2),
                                 "min_seconds": round(min(seconds), 2), "max_seconds": round(max(seconds), 2)}
        ratios = [r.runs["ours"].seconds / r.runs["pyFM"].seconds for r in rows if "ours" in r.runs and "pyFM" in r.runs]
        if ratios:
            entry["ours_over_pyfm"] = {"median": round(float(np.median(ratios)), 2),
                                       "min": round(min(ratios), 2), "max": round(max(ratios), 2)}
        figures[name] = entry
    return figures


def print_speed(figures: dict) -> None:
    if not figures:
        return
    print("\nspeed (median seconds, range; ours / pyFM run by run):")
    for name, entry in figures.items():
        cells = [f"{method} {f['median_seconds']:.1f}s ({f['min_seconds']:.1f}–{f['max_seconds']:.1f})"
                 for method, f in entry.items() if method in ("ours", "pyFM")]
        if "ours_over_pyfm" in entry:
            r = entry["ours_over_pyfm"]
            cells.append(f"ours / pyFM {r['median']:.2f} ({r['min']:.2f}–{r['max']:.2f})")
        print(f"  {name}, {entry['runs']} run(s): " + ", ".join(cells))


def print_summary(summary: dict, totals: dict) -> None:
    print("\nper family (mean / min score, median seconds, mirrored: all / without warning; weakest pair):")
    for family, methods in summary.items():
        for method, f in methods.items():
            print(f"  {family:9s} {method:12s} {f['mean_accuracy']:.3f} / {f['min_accuracy']:.3f}  "
                  f"{f['median_seconds']:6.1f}s  mirrored {f['mirrored']}/{f['mirrored_silent']}  "
                  f"weakest: {f['weakest_pair']}"
                  + (f"  map {f['mean_map_accuracy']:.3f}, error {f['mean_map_error_median_mm']:.0f} mm" if "mean_map_accuracy" in f else ""))
    print("\nall families:")
    for method, f in totals.items():
        if isinstance(f, dict):
            print(f"  {method:12s} mean {f['mean_accuracy']:.3f} over {f['pairs']} pairs, median {f['median_seconds']:.1f}s, "
                  f"mirrored {f['mirrored']} ({f['mirrored_silent']} without warning)")
        else:
            print(f"  {method}: {f}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench bodies", description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="three pairs (pose, subject, nonrest), no speed section")
    parser.add_argument("--no-pyfm", action="store_true", help="leave pyFM out even when it is installed")
    parser.add_argument("--no-landmarks", action="store_true", help="skip the runs with five landmark pairs")
    parser.add_argument("--no-speed", action="store_true", help="skip the 7K / 13K / 53K speed pairs")
    parser.add_argument("--families", nargs="+", choices=FAMILIES + EXTRA_FAMILIES,
                        help="only these families (asymmetric: 12 pairs of two posed bodies; folded: 8 pairs with the arms folded "
                             "across the chest on one side; random: 12 pairs of random bodies in random poses; these three "
                             "run only when named)")
    parser.add_argument("--speed-only", action="store_true", help="only the speed pairs (--sizes)")
    parser.add_argument("--per-family", type=int, default=4, help="pairs of each family (default 4; at most 5 to 10)")
    parser.add_argument("--pyfm-landmarks", action="store_true", help="also run pyFM with the five landmark pairs")
    parser.add_argument("--sizes", type=int, nargs="*", default=sorted({size for size, _, _ in SPEED_PAIRS}),
                        help="vertex counts of the speed pairs (default 7000 13380 50000; two pairs at 7000)")
    parser.add_argument("--repeats", type=int, default=1, metavar="N",
                        help="run each speed pair N times, ours and pyFM in turn each time (default 1); the speed "
                             "summary gives medians and the median of the runs' ratios")
    parser.add_argument("--polish-size", type=int, default=0, metavar="K",
                        help="pass --polish-size K to ours (the optional final rounds at K eigenfunctions)")
    parser.add_argument("--extrinsic-refinement", choices=["off", "on", "auto"],
                        help="pass --extrinsic-refinement to ours (the extrinsic refinement of the final map; "
                             "default: the command line's, auto)")
    parser.add_argument("--out", help="write the figures as JSON")
    args = parser.parse_args(argv)
    use_pyfm = not args.no_pyfm and pyfm_available()
    ours_options = ("--polish-size", str(args.polish_size)) if args.polish_size else ()
    if args.extrinsic_refinement:
        ours_options += ("--extrinsic-refinement", args.extrinsic_refinement)
    if not args.no_pyfm and not use_pyfm:
        print("pyFM is not installed (pip install 'indicator-basis-transfer[bench]'): ours only", flush=True)
    families = tuple(args.families) if args.families else FAMILIES
    plan = [p for p in pair_plan(args.quick, args.per_family, families) if p[0] in families]
    if args.speed_only:
        plan = []
    if any(p[3] in ("decimate", "voxel", "isotropic") for p in plan):
        from .correspondence import blender_available

        if not blender_available():
            print("bpy is not importable: the remeshed pairs are left out", flush=True)
            plan = [p for p in plan if p[3] not in ("decimate", "voxel", "isotropic")]
    results: list[PairResult] = []
    compile_package()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="ib_bodies_") as tmp:
        folder = Path(tmp)
        for family, source, target, change in plan:
            pair = make_pair(family, source, target, change, seed=len(results))
            results.append(measure(pair, folder, use_pyfm, not args.no_landmarks, args.pyfm_landmarks, ours_options))
            print_pair(results[-1])
            save(args.out, results)
        if not args.quick and not args.no_speed and not args.families:
            seed = len(results)  # one seed per pair made, whatever the repeats
            for size, source, target in SPEED_PAIRS:
                if size not in args.sizes:
                    continue
                pair = sized_pair(size, source, target, seed=seed)
                seed += 1
                for _ in range(max(1, args.repeats)):
                    results.append(measure(pair, folder, use_pyfm, False, ours_options=ours_options))
                    print_pair(results[-1])
                    save(args.out, results)
    summary, totals = family_summary(results), overall(results)
    print_summary(summary, totals)
    print_speed(speed_summary(results))
    print(f"\nbench seconds: {time.perf_counter() - start:.0f}")
    save(args.out, results)
    return 0


def save(path: str | None, results: list[PairResult]) -> None:
    """Write the figures so far as JSON (after every pair, so a run cut short keeps what it measured)."""
    if not path:
        return
    Path(path).write_text(json.dumps({
        "summary": family_summary(results), "overall": overall(results), "speed": speed_summary(results),
        "pairs": [{**asdict(r), "runs": {m: {**asdict(run), "mirrored": run.mirrored, "mirror_warned": run.mirror_warned}
                                         for m, run in r.runs.items()}} for r in results],
    }, indent=1))


if __name__ == "__main__":
    raise SystemExit(main())
