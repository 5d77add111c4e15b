"""Quality of the estimated correspondence on the bundled CC0 human.

``python -m bench correspondence [--poses NAME ...] [--variants SEED ...] [--strong-variants SEED ...] [--strong-poses NAME ...] [--strong-strength S] [--partial PARTS ...] [--no-reverse] [--quick] [--no-blender] [--subdivide LEVELS] [--cluster N] [--mixed] [--proxy auto|on|off] [--out FILE.json]``

Body-part segments (the 163 skin-weight bones grouped into parts, each
vertex to its dominant part) go from the rest body to each target through
the Indicator Basis with the *estimated* map; the **label accuracy** is the
share of target vertices whose strongest transferred group is the right
part (a vertex with no weight at all counts as wrong). Soft groups go
along in the same run: each part's summed skin weight, whose **weight
error** is eq. 15 against the true weights on the target, averaged over
the parts. Both are given for each output rule (``ib``: the paper's
eq. 13; ``pointmap``: the pull-back through the estimated point map;
``hybrid``, the default: the pull-back where the map is continuous, the
basis where it tears; ``ib_addon.output_rules``). Cases:

- rest → posed (same topology, but run intrinsic, not identity), with the
  5 landmark pairs head top, both hand tips, both heels, and with none;
- rest → another subject: the body with other proportions (bones
  lengthened or shortened, limbs thickened or thinned,
  :func:`~bench.variants.subject_variant`, seeds 1 and 2), walking,
  with 5 landmark pairs and with none: intrinsic;
- rest → a strong variant (``--strong-variants 3 4``, twice those changes
  by default, ``--strong-strength``), walking (``--strong-poses``, taken in
  turn) and decimated to half its vertices (Blender's decimate; without
  ``bpy`` not decimated), with 5 landmark pairs and with none: intrinsic,
  outside the bar;
- every intrinsic case without landmarks three times: as by default (up to
  60K vertices: with automatic landmarks, ``+N auto lm`` in the method
  column: N extremities paired, ``IntrinsicOptions.automatic_landmarks``;
  and estimated both ways, ``inv`` when the inverse of the reverse map won,
  ``IntrinsicOptions.both_directions``), without the automatic landmarks
  (``auto lm off``) and one way only (``one way``);
- the reverse cases (``--no-reverse`` skips them): each decimated strong
  variant and each remeshed body as the source, the rest body the target,
  intrinsic without landmarks, by default and one way only, and Data
  Transfer;
- rest → ``notoes.obj`` (other connectivity, same pose): spatial; and the
  same file in centimetres, Z up and moved, through the automatic mode
  (:func:`~ib_addon.correspondence.common_placement`);
- rest → posed and remeshed (Blender's voxel remesh, and decimate, of the
  posed copy), with 5 landmark pairs and with none: intrinsic;
- rest → posed (the first pose) through two *given* faulty maps
  (:func:`noisy_maps`): a tenth of the vertices sent to random places,
  and every vertex moved by a small random offset; these show where each
  output rule holds up (a given map: no landmarks, no Data Transfer);
- with ``--partial hand.L+hand.R head …`` the first pose without those
  parts (their triangles and vertices removed): a partial target,
  intrinsic, without landmarks;
- each pair also through Blender's own Data Transfer (vertex groups,
  nearest face interpolated) when ``bpy`` is importable.

``--subdivide 2`` runs the posed and variant cases with the rest body and
every target Loop-subdivided twice (214K vertices each, the same
connectivity, so the truth is still the identity): the large-mesh path of
the intrinsic map (docs/correspondence.md) on realistic pairs. The strong
variants are then subdivided like the others instead of decimated, and
their reverse cases run between the subdivided bodies.
``--cluster N`` then merges the rest body's vertices by a grid clustering
to about N vertices (:func:`~bench.speed.vertex_clusters`) and
every target by the same clusters, so the truth stays the identity
(``--subdivide 2 --cluster 110000``: a 110K pair). ``--mixed`` adds
meshes of different sizes: the resized rest body onto the first pose and
the strong variants at the bundled body's own 13K vertices (the first
vertices of its subdivision, so the truth is known), and those variants
back onto it, without landmarks.

The mean geodesic error of the point map is measured on 500 target
vertices (seeded) as the edge-graph distance on the unit-area rest body
between the estimated and the true source vertex (unit area: normalised
by √area). For Data Transfer the point map is its nearest surface point.
Seconds are wall clock for the map estimation alone (spectra excluded,
listed apart).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np
import trimesh
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ib_addon.alignment import SurfaceIndex
from ib_addon.correspondence import PROXY_ABOVE_VERTICES, IntrinsicOptions, estimate_map
from ib_addon.metrics import label_accuracy, relative_error
from ib_addon.output_rules import OUTPUT_RULES
from ib_addon.settings import Settings
from ib_addon.shape import Shape
from ib_addon.transfer import transfer_groups
from . import makehuman
from .blender_baseline import data_transfer
from ib_addon.proxy import cluster_means
from .speed import vertex_clusters
from .variants import subject_variant

#: Landmarks of the benchmark (names of :func:`makehuman.landmarks`).
LANDMARKS = ("head_top", "hand_tip.L", "hand_tip.R", "heel.L", "heel.R")
#: Target vertices sampled for the geodesic error.
GEODESIC_SAMPLES = 500
#: Voxel size (metres) of the remeshed targets, and the decimation ratio.
VOXEL_SIZE = 0.015
DECIMATE_RATIO = 0.5
#: Y up → Z up (x, y, z) ↦ (x, -z, y): a copy exported with another up axis.
Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
#: Strength of the strong variants' proportion changes (:func:`variants.subject_factors`: lengths ±24 %, girths ±36 %).
STRONG_VARIANT = 2.0


def star_pose() -> dict:
    """Both arms raised by 50° and both legs spread by 45° (rotations about the forward axis)."""
    mirror = np.diag([-1.0, 1.0, 1.0])
    rotations = {}
    for bone, angle in (("upperarm01.L", 50.0), ("upperleg01.L", 45.0)):
        left = makehuman.rotation_matrix((0.0, 0.0, 1.0), angle)
        rotations[bone] = left
        rotations[bone.replace(".L", ".R")] = mirror @ left @ mirror
    return rotations


def pose_rotations(name: str) -> dict:
    """``star`` (:func:`star_pose`) or a pose of :data:`makehuman.POSES`."""
    if name == "star":
        return star_pose()
    if name not in makehuman.POSES:
        raise SystemExit(f"unknown pose {name!r}; choose star or one of {', '.join(makehuman.POSES)}")
    return makehuman.POSES[name]


def geodesic_error(source: Shape, p2p: np.ndarray, truth: np.ndarray, seed: int = 0) -> float:
    """Mean edge-graph distance on the unit-area source between ``p2p[y]`` and ``truth[y]`` over sampled y."""
    rng = np.random.default_rng(seed)
    rows = rng.choice(truth.size, size=min(GEODESIC_SAMPLES, truth.size), replace=False)
    found = source.mesh.active_of_input[p2p[rows]]
    true = source.mesh.active_of_input[truth[rows]]
    distances = dijkstra(source.graph, directed=False, indices=true)
    return float(distances[np.arange(rows.size), found].mean())


#: Share of target vertices a faulty given map sends to random vertices (:func:`noisy_maps`) …
OUTLIER_SHARE = 0.1

#: … and the spread, at unit area, of the random offset of every vertex of the other faulty map.
JITTER = 0.01


def noisy_maps(vertices: np.ndarray, seed: int = 0) -> dict[str, np.ndarray]:
    """Two faulty versions of the identity map on vertices at unit area (seeded).

    ``outliers``: ``OUTLIER_SHARE`` of the vertices go to random vertices
    (a map torn in places, as where a match fails); ``jitter``: every vertex
    goes to the vertex nearest its position moved by a normal offset of
    spread ``JITTER`` (a few edge lengths at 13K vertices: continuous
    but blurred, as a map of poor precision).
    """
    rng = np.random.default_rng(seed)
    n = vertices.shape[0]
    outliers = np.arange(n)
    moved = rng.random(n) < OUTLIER_SHARE
    outliers[moved] = rng.integers(n, size=int(moved.sum()))
    jitter = cKDTree(vertices).query(vertices + JITTER * rng.normal(size=vertices.shape), k=1)[1]
    return {f"{int(100 * OUTLIER_SHARE)}% outliers": outliers, f"jitter {JITTER}": jitter}


def data_transfer_weights(source_vertices, source_faces, groups: np.ndarray, target_vertices, target_faces) -> np.ndarray:
    """Blender's Data Transfer of vertex groups, nearest face interpolated: weights (n_target × G)."""
    named = {f"g{column:03d}": groups[:, column] for column in range(groups.shape[1])}
    return data_transfer(source_vertices, source_faces, named, target_vertices, target_faces)


def blender_available() -> bool:
    try:
        import bpy  # noqa: F401
    except ImportError:
        return False
    return True


class Bench:
    """The rest body, its segments and landmarks, and the rows measured so far."""

    def __init__(self, settings: Settings, use_blender: bool, subdivisions: int = 0, cluster: int = 0, proxy: str = "auto"):
        self.body = makehuman.load_body()
        self.proxy = proxy  # IntrinsicOptions.proxy of every intrinsic estimate
        self.subdivisions = subdivisions
        self.part_names, labels, segments = makehuman.body_part_segments(self.body)
        fine, fine_faces = self.subdivided_only(self.body.vertices)
        # the clusters of the rest body, kept for every pose (so the truth stays the identity)
        self.clusters = vertex_clusters(fine, fine_faces, cluster) if cluster else None
        self.source_vertices, self.faces = self.merged(fine, fine_faces)
        # Loop subdivision keeps the body's vertices first; a new vertex (or a cluster) takes the part of the nearest of them
        nearest = cKDTree(fine[: labels.size]).query(self.source_vertices, k=1)[1]
        self.labels, self.segments = labels[nearest], segments[nearest]
        self.groups = {name: self.segments[:, j] for j, name in enumerate(self.part_names)}
        # soft groups: each part's summed skin weight (the body's own; new vertices of a subdivision take the nearest)
        self.part_weights = makehuman.body_part_weights(self.body)[1][nearest]
        self.soft_groups = {f"{name} (weight)": self.part_weights[:, j] for j, name in enumerate(self.part_names)}
        self.landmarks = makehuman.landmarks(self.body)
        if self.clusters is not None:  # the vertex nearest to each landmark
            tree = cKDTree(self.source_vertices)
            self.landmarks = {name: int(tree.query(fine[vertex])[1]) for name, vertex in self.landmarks.items()}
        self.settings = settings
        self.use_blender = use_blender
        start = time.perf_counter()
        self.source = Shape(self.source_vertices, self.faces)
        self.source.spectrum(settings.k)
        self.source_spectrum_seconds = time.perf_counter() - start
        self.rows: list[dict] = []

    def subdivided_only(self, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The body's connectivity with ``vertices``, Loop-subdivided ``subdivisions`` times."""
        faces = self.body.faces
        for _ in range(self.subdivisions):
            vertices, faces = trimesh.remesh.subdivide_loop(vertices, faces)
        return np.asarray(vertices), np.asarray(faces)

    def subdivided(self, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The body's connectivity with ``vertices``, Loop-subdivided ``subdivisions`` times and then, with
        ``--cluster``, merged by the rest body's vertex clusters (the same for every pose)."""
        return self.merged(*self.subdivided_only(vertices))

    def merged(self, vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A subdivided pose merged by the rest body's vertex clusters (as it is without ``--cluster``)."""
        if self.clusters is None:
            return vertices, faces
        cluster, cluster_faces = self.clusters
        return cluster_means(vertices, cluster), cluster_faces

    def body_vertices_on_source(self) -> np.ndarray:
        """Each vertex of the bundled body as a vertex of the (resized) rest body: Loop subdivision keeps the
        body's vertices first, and ``--cluster`` merges each into its cluster."""
        count = self.body.vertices.shape[0]
        return np.arange(count) if self.clusters is None else self.clusters[0][:count]

    def landmark_pairs(self, target_vertices: np.ndarray, posed: np.ndarray) -> np.ndarray:
        """Source landmark vertices and the target vertices nearest to their posed positions."""
        sources = np.array([self.landmarks[name] for name in LANDMARKS])
        targets = cKDTree(target_vertices).query(posed[sources], k=1)[1]
        return np.stack([sources, targets], axis=1)

    def run(self, case: str, vertices, faces, truth: np.ndarray, mode: str, landmark_counts=(0,), posed=None, p2p=None,
            data_transfer: bool = True):
        """Measure one target for each landmark count, and Data Transfer once (``p2p``: the given map of mode p2p)."""
        start = time.perf_counter()
        target = Shape(vertices, faces)
        target.spectrum(self.settings.target_k)
        spectrum_seconds = time.perf_counter() - start
        labels = self.labels[truth]
        # without landmarks the intrinsic map finds some of its own and runs both ways (the defaults);
        # "auto lm off" and "one way" run it without each
        runs = [(count, {}) for count in landmark_counts]
        if mode == "intrinsic" and 0 in landmark_counts:
            at = runs.index((0, {})) + 1
            runs[at:at] = [(0, {"automatic_landmarks": "off"}), (0, {"both_directions": "off"})]
        for count, choices in runs:
            pairs = self.landmark_pairs(vertices, posed)[:count] if count else None
            start = time.perf_counter()
            estimate = estimate_map(
                self.source, target, self.settings.k, self.settings.target_k, mode, p2p=p2p, landmarks=pairs,
                options=IntrinsicOptions(**choices, proxy=self.proxy),
            )
            seconds = time.perf_counter() - start
            by_rule = self.by_rule(self.source, target, {**self.groups, **self.soft_groups}, estimate, labels,
                                   self.part_weights[truth])
            self.record(case, estimate, count, choices, len(vertices), by_rule,
                        geodesic_error(self.source, estimate.p2p, truth), seconds, spectrum_seconds)
        if self.use_blender and data_transfer:
            start = time.perf_counter()
            both = data_transfer_weights(
                self.source_vertices, self.faces, np.hstack([self.segments, self.part_weights]), vertices, faces
            )
            seconds = time.perf_counter() - start
            hit = SurfaceIndex(self.source_vertices, self.faces).closest(np.asarray(vertices, dtype=np.float64))
            nearest = hit.nearest_corner(self.faces)
            self.record_data_transfer(case, both, labels, self.part_weights[truth], target,
                                      geodesic_error(self.source, nearest, truth), seconds)

    def by_rule(self, source: Shape, target: Shape, groups: dict, estimate, labels: np.ndarray, true_weights: np.ndarray) -> dict:
        """Label accuracy and weight error of each output rule through one estimate (segments, then soft groups)."""
        by_rule = {}
        for rule in OUTPUT_RULES:
            result = transfer_groups(source, target, groups, replace(self.settings, output_rule=rule), map_estimate=estimate)
            segments, soft = np.split(result.weights, 2, axis=1)
            by_rule[rule] = {
                "label_accuracy": label_accuracy(segments, labels),
                "weight_error": self.weight_error(soft, true_weights, target),
            }
        return by_rule

    def record(self, case: str, estimate, count: int, choices: dict, vertex_count: int, by_rule: dict,
               geodesic: float, seconds: float, spectrum_seconds: float) -> None:
        """Add (and print) the row of one estimate; ``choices`` are the IntrinsicOptions it ran with."""
        quality = estimate.quality
        found = quality.found_landmarks
        inverse = quality.reversed
        method = f"ours ({estimate.mode})" + (f" +{found} auto lm" if found else "") + (" inv" if inverse else "")
        method += " proxy" if quality.proxy is not None else ""
        method += "".join(f" {label}" for key, label in (("automatic_landmarks", "auto lm off"), ("both_directions", "one way"))
                          if choices.get(key) == "off")
        self.rows.append({
            "case": case, "method": method, "landmarks": count,
            "automatic": choices.get("automatic_landmarks", "auto"), "both_directions": choices.get("both_directions", "auto"),
            "automatic_landmarks": found, "direction": None if quality.direction is None else quality.direction.as_dict(),
            "proxy": None if quality.proxy is None else list(quality.proxy.vertices),
            "target_vertices": int(vertex_count),
            "label_accuracy": by_rule[self.settings.output_rule]["label_accuracy"],
            "weight_error": by_rule[self.settings.output_rule]["weight_error"],
            "by_rule": by_rule,
            "geodesic_error": geodesic,
            "map_seconds": seconds, "spectrum_seconds": spectrum_seconds,
            "quality": {k: v for k, v in quality.as_dict().items() if k in ("coverage", "orientation", "stretch", "mean_gap")},
        })
        self.print_row(self.rows[-1])

    def record_data_transfer(self, case: str, both: np.ndarray, labels: np.ndarray, true_weights: np.ndarray, target: Shape,
                             geodesic: float, seconds: float) -> None:
        """Add (and print) the row of Blender's Data Transfer: ``both`` holds the segments, then the soft groups."""
        weights, soft = np.split(both, 2, axis=1)
        self.rows.append({
            "case": case, "method": "Blender Data Transfer", "landmarks": 0, "target_vertices": int(target.input_vertex_count),
            "label_accuracy": label_accuracy(weights, labels),
            "weight_error": self.weight_error(soft, true_weights, target),
            "geodesic_error": geodesic,
            "map_seconds": seconds, "spectrum_seconds": 0.0, "quality": {},
        })
        self.print_row(self.rows[-1])

    def run_reverse(self, case: str, vertices, faces, truth: np.ndarray) -> None:
        """The other way round: the groups go from ``vertices`` (``truth``: its vertices' rest-body vertices) to the rest body.

        Intrinsic without landmarks, by default and one way only, and Data Transfer.
        """
        start = time.perf_counter()
        source = Shape(vertices, faces)
        source.spectrum(self.settings.k)
        spectrum_seconds = time.perf_counter() - start
        groups = {name: values[truth] for name, values in {**self.groups, **self.soft_groups}.items()}
        identity = np.arange(self.source.vertex_count)
        for choices in ({}, {"both_directions": "off"}):
            start = time.perf_counter()
            estimate = estimate_map(
                source, self.source, self.settings.k, self.settings.target_k, "intrinsic", options=IntrinsicOptions(**choices, proxy=self.proxy)
            )
            seconds = time.perf_counter() - start
            by_rule = self.by_rule(source, self.source, groups, estimate, self.labels, self.part_weights)
            # each rest vertex's image, taken back to the rest body by the truth, against the vertex itself
            self.record(case, estimate, 0, choices, self.source.vertex_count, by_rule,
                        geodesic_error(self.source, truth[estimate.p2p], identity), seconds, spectrum_seconds)
        if self.use_blender:
            start = time.perf_counter()
            both = data_transfer_weights(
                vertices, faces, np.hstack([self.segments[truth], self.part_weights[truth]]), self.source_vertices, self.faces
            )
            seconds = time.perf_counter() - start
            nearest = SurfaceIndex(np.asarray(vertices, dtype=np.float64), faces).closest(self.source_vertices).nearest_corner(faces)
            self.record_data_transfer(case, both, self.labels, self.part_weights, self.source,
                                      geodesic_error(self.source, truth[nearest], identity), seconds)

    def weight_error(self, weights: np.ndarray, true_weights: np.ndarray, target: Shape) -> float:
        """Mean over parts of eq. 15 for the soft part weights: ``∫ (w - w_true)² / ∫ w_true²`` on the target."""
        return float(relative_error(true_weights, weights, target.input_mass).mean())

    @staticmethod
    def print_row(row: dict) -> None:
        by_rule = row.get("by_rule")
        if by_rule:
            accuracies = " ".join(f"{by_rule[rule]['label_accuracy']:>7.4f}" for rule in OUTPUT_RULES)
            errors = " ".join(f"{by_rule[rule]['weight_error']:>7.4f}" for rule in OUTPUT_RULES)
        else:
            accuracies = f"{row['label_accuracy']:>7.4f}" + " " * 16
            errors = f"{row['weight_error']:>7.4f}" + " " * 16
        print(
            f"{row['case']:<38} {row['method']:<34} {row['landmarks']:>3} {row['target_vertices']:>7}"
            f" {accuracies} {errors} {row['geodesic_error']:>8.4f} {row['map_seconds']:>7.1f}"
            f" {row['spectrum_seconds']:>7.1f}",
            flush=True,
        )


HEADER = (
    f"{'':<38} {'':<34} {'':>3} {'':>7} {'label accuracy':<23} {'weight error (eq. 15)':<23}\n"
    f"{'case':<38} {'method':<34} {'lm':>3} {'verts':>7} "
    + " ".join(f"{rule:>7}" for rule in OUTPUT_RULES) + " "
    + " ".join(f"{rule:>7}" for rule in OUTPUT_RULES)
    + f" {'geodesic':>8} {'map s':>7} {'spec s':>7}"
)

#: The quality bar of the correspondence, as (case prefix, method prefix, landmarks, least label accuracy).
BAR = (
    ("posed", "ours", 5, 0.95),
    ("posed", "ours", 0, 0.90),
    ("variant", "ours", 5, 0.90),
    ("variant", "ours", 0, 0.90),
    ("notoes", "ours", 0, 0.97),
    ("posed+", "ours", 5, 0.90),
)


def without_parts(vertices, faces, labels, parts, names):
    """The mesh without the triangles touching the ``parts`` (names of ``names``) and without the vertices left over.

    Returns the vertices, faces and, for each vertex kept, its index in
    ``vertices`` (the ground truth of a target cut from the source's
    connectivity).
    """
    unknown = [part for part in parts if part not in names]
    if unknown:
        raise SystemExit(f"unknown part(s) {unknown}; parts are {', '.join(names)}")
    removed = np.isin(labels[faces], [names.index(part) for part in parts]).any(axis=1)
    kept = np.unique(faces[~removed])
    remap = np.full(len(vertices), -1)
    remap[kept] = np.arange(kept.size)
    return vertices[kept], remap[faces[~removed]], kept


def summary(rows: list[dict]) -> list[str]:
    """The bar's lines: worst label accuracy over the matching rows against each threshold."""
    lines = []
    for case, method, count, threshold in BAR:
        matching = [
            r for r in rows
            if r["case"].split(" ")[0].startswith(case) and (case != "posed" or "+" not in r["case"])
            and r["method"].startswith(method) and r["landmarks"] == count and r.get("automatic") != "off"
            and r.get("both_directions") != "off" and not r["case"].startswith("reverse")
        ]
        if not matching:
            continue
        worst = min(matching, key=lambda r: r["label_accuracy"])
        verdict = "ok" if worst["label_accuracy"] >= threshold else "below"
        lines.append(f"{case:<8} {count} landmarks: worst {worst['label_accuracy']:.4f} ({worst['case']}) vs ≥ {threshold:.2f}: {verdict}")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench correspondence", description=__doc__.split("\n\n")[0])
    parser.add_argument("--poses", nargs="+", default=["star", "sitting"], help="star and/or names of makehuman.POSES")
    parser.add_argument("--remesh", nargs="*", default=["voxel", "decimate"], choices=["voxel", "decimate"],
                        help="remeshings of the first pose (needs bpy)")
    parser.add_argument("--variants", type=int, nargs="*", default=[1, 2],
                        help="seeds of the other subjects (bench.variants), walking; none to skip")
    parser.add_argument("--strong-variants", type=int, nargs="*", default=[3, 4],
                        help="seeds of other subjects with stronger proportion changes, posed and decimated "
                             "(decimated only with bpy); none to skip")
    parser.add_argument("--strong-poses", nargs="+", default=["walking"],
                        help="poses of the strong variants, taken in turn (names of makehuman.POSES)")
    parser.add_argument("--strong-strength", type=float, default=STRONG_VARIANT,
                        help="scale of their proportion changes (1: the other subjects')")
    parser.add_argument("--partial", nargs="*", default=[], metavar="PARTS",
                        help="partial targets: the first pose without the parts named (joined by +, e.g. "
                             "hand.L+hand.R or head), their vertices removed; none by default")
    parser.add_argument("--no-reverse", action="store_true",
                        help="skip the reverse cases (the strong variants and remeshed bodies as sources, the rest body the target)")
    parser.add_argument("--quick", action="store_true", help="only the first pose, no remeshing, no other subjects")
    parser.add_argument("--no-blender", action="store_true", help="skip Blender's Data Transfer and the remeshed cases")
    parser.add_argument("--subdivide", type=int, default=0, metavar="LEVELS",
                        help="Loop-subdivide the rest body and every posed or variant target LEVELS times "
                             "(2: 214K vertices; same connectivity, so the truth stays the identity; the strong variants "
                             "subdivided instead of decimated); the notoes, remeshed and partial cases are skipped")
    parser.add_argument("--cluster", type=int, default=0, metavar="VERTICES",
                        help="then vertex-cluster the rest body to about VERTICES vertices and every target by the "
                             "same clusters (after --subdivide 2, 110000: a mid-size pair); skips what --subdivide skips")
    parser.add_argument("--mixed", action="store_true",
                        help="with --subdivide: also map the resized rest body onto the first pose and the strong "
                             "variants at the bundled body's own 13K vertices, and those variants back (meshes of "
                             "different sizes; no landmarks)")
    parser.add_argument("--proxy", default="auto", choices=["auto", "on", "off"],
                        help="the intrinsic map's proxies (IntrinsicOptions.proxy; auto: above "
                             f"{PROXY_ABOVE_VERTICES // 1000}K vertices)")
    parser.add_argument("--k", type=int, default=Settings().k)
    parser.add_argument("--out", help="write the rows as JSON")
    args = parser.parse_args(argv)
    use_blender = not args.no_blender and blender_available()
    bench = Bench(Settings(k=args.k), use_blender, args.subdivide, args.cluster, args.proxy)
    resized = bool(args.subdivide or args.cluster)
    poses = args.poses[:1] if args.quick else args.poses
    print(f"rest body: {bench.source.vertex_count} vertices, {len(bench.part_names)} parts; source spectrum {bench.source_spectrum_seconds:.1f} s")
    print(HEADER)
    identity = np.arange(bench.source_vertices.shape[0])
    posed_copies = {}
    reverse = []  # (case, vertices, faces, truth) of sources for the reverse cases
    for pose in poses:
        posed = makehuman.pose_body(bench.body, pose_rotations(pose))
        posed_copies[pose] = posed
        fine, _ = bench.subdivided(posed)
        bench.run(f"posed {pose}", fine, bench.faces, identity, "intrinsic", (5, 0), fine)
    if not args.quick:
        # given maps with faults of two kinds, on the first pose: where each output rule holds up
        posed = posed_copies[poses[0]]
        fine, _ = bench.subdivided(posed)
        for name, faulty in noisy_maps(bench.source.mesh.vertices, seed=0).items():
            bench.run(f"faulty map: {name}", fine, bench.faces, identity, "p2p", (0,), fine, p2p=faulty,
                      data_transfer=False)
    for seed in [] if args.quick else args.variants:
        other, _ = bench.subdivided(subject_variant(bench.body, seed=seed, pose="walking"))
        bench.run(f"variant {seed} walking", other, bench.faces, identity, "intrinsic", (5, 0), other)
    strong = strong_variants(bench.body, args.strong_variants, args.strong_poses, args.strong_strength)
    for name, other in [] if args.quick else strong:
        if resized:  # subdivided like the rest body instead of decimated, so the truth stays the identity
            other, _ = bench.subdivided(other)
            bench.run(name, other, bench.faces, identity, "intrinsic", (5, 0), other)
            reverse.append((f"reverse: {name}", other, bench.faces, identity))
        elif use_blender:
            from .remesh import remesh

            vertices, faces = remesh(other, bench.body.faces, "decimate", voxel_size=VOXEL_SIZE, ratio=DECIMATE_RATIO)
            truth, _ = makehuman.closest_vertex_map(vertices, other, bench.body.faces)
            bench.run(f"{name}+dec", vertices, faces, truth, "intrinsic", (5, 0), other)
            reverse.append((f"reverse: {name}+dec", vertices, faces, truth))
        else:
            bench.run(name, other, bench.faces, identity, "intrinsic", (5, 0), other)
    for spec in [] if resized else args.partial:
        vertices, faces, kept = without_parts(posed_copies[poses[0]], bench.faces, bench.labels, spec.split("+"), bench.part_names)
        bench.run(f"partial {poses[0]} -{spec}", vertices, faces, kept, "intrinsic", (0,), posed_copies[poses[0]])
    if resized and args.mixed:
        truth = bench.body_vertices_on_source()
        posed = posed_copies[poses[0]]
        bench.run(f"13K posed {poses[0]}", posed, bench.body.faces, truth, "intrinsic", (0,))
        for name, other in strong:
            bench.run(f"13K {name}", other, bench.body.faces, truth, "intrinsic", (0,))
            reverse.append((f"reverse: 13K {name}", other, bench.body.faces, truth))
    if resized:
        for case, vertices, faces, truth in [] if args.no_reverse else reverse:
            bench.run_reverse(case, vertices, faces, truth)
        return finish(bench.rows, args.out)
    notoes_vertices, notoes_faces = makehuman.load_notoes()
    truth, _ = makehuman.ground_truth_p2p_to_body(notoes_vertices, bench.body)
    bench.run("notoes", notoes_vertices, notoes_faces, truth, "spatial")
    # the same file as another tool may give it back: centimetres, Z up instead of Y up, moved; the automatic mode
    turned = 100.0 * notoes_vertices @ Z_UP.T + np.array([40.0, -25.0, 90.0])
    bench.run("notoes cm, Z up (auto)", turned, notoes_faces, truth, "auto")
    if use_blender and not args.quick:
        from .remesh import remesh

        pose = poses[0]
        posed = posed_copies[pose]
        for mode in args.remesh:
            vertices, faces = remesh(posed, bench.body.faces, mode, voxel_size=VOXEL_SIZE, ratio=DECIMATE_RATIO)
            truth, _ = makehuman.closest_vertex_map(vertices, posed, bench.body.faces)
            bench.run(f"posed+{mode} {pose}", vertices, faces, truth, "intrinsic", (5, 0), posed)
            reverse.append((f"reverse: posed+{mode} {pose}", vertices, faces, truth))
    for case, vertices, faces, truth in [] if args.no_reverse else reverse:
        bench.run_reverse(case, vertices, faces, truth)
    return finish(bench.rows, args.out)


def strong_variants(body, seeds, poses, strength: float) -> list[tuple[str, np.ndarray]]:
    """Each strong variant's case name and vertices (the body's connectivity): seed i in pose ``poses[i mod len]``."""
    chosen = [(seed, poses[number % len(poses)]) for number, seed in enumerate(seeds)]
    return [(f"strong variant {seed} {pose}", subject_variant(body, seed=seed, pose=pose, strength=strength))
            for seed, pose in chosen]


def finish(rows: list[dict], out: str | None) -> int:
    """Print the bar's summary and write the rows (``--out``)."""
    print()
    for line in summary(rows):
        print(line)
    if out:
        with open(out, "w") as stream:
            json.dump(rows, stream, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
