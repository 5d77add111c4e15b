"""The pairs of the many-bodies benchmark: subjects, poses, remeshed, partial and noisy targets.

Every pair is a source mesh with the bundled connectivity (so the body-part
labels of :func:`makehuman.body_part_segments` hold on it unchanged) and a
target whose vertex order is **shuffled** (nothing can use the shared
order), with the ground truth ``truth[target vertex] = source vertex``.
Families:

- ``pose``: a subject at rest → the same subject posed;
- ``subject``: the bundled body at rest → another subject posed;
- ``remeshed``: the bundled body at rest → another subject posed and
  remeshed by Blender (``decimate`` to half the faces, ``voxel`` remesh,
  ``isotropic``: QuadriFlow), truth by the closest point on the posed
  subject's surface (:func:`makehuman.closest_vertex_map`);
- ``partial``: the bundled body at rest → another subject posed with a
  hole (a geodesic disc of the chest or back cut out), a hand removed, or
  scan-like noise (every vertex moved along its normal by a normal
  offset of 2 mm spread, plus 1 mm tangential);
- ``nonrest``: a subject in one pose → another subject in another pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import dijkstra

from . import makehuman, random_poses, subjects

#: Landmarks given in the "with landmarks" runs (names of :func:`makehuman.landmarks`).
LANDMARKS = ("head_top", "hand_tip.L", "hand_tip.R", "heel.L", "heel.R")
#: Poses every subject takes (of :data:`makehuman.POSES`).
POSE_NAMES = ("walking", "arms_up", "sitting", "torso_twist", "waving", "left_leg_raised", "bend_forward")
FAMILIES = ("pose", "subject", "remeshed", "partial", "nonrest")
#: Families run only when asked for (``--families``): ``asymmetric``, two posed subjects neither of which is
#: symmetric as placed (walking, torso twisted, waving, left leg raised), as registered scans of people in
#: several poses give; ``folded``, a subject with its arms folded across the chest
#: (:data:`makehuman.ARMS_FOLDED`) on one side; ``random``, random subjects in random poses turned a little about
#: up (:mod:`bench.random_poses`), from the bundled body at rest or from another random body, one target in four
#: remeshed.
EXTRA_FAMILIES = ("asymmetric", "folded", "random")
#: The first seed of the ``random`` family's bodies (other seeds than ``bench scene_axes`` and the tests read), and
#: how far they are turned about up.
RANDOM_SEED = 8000
RANDOM_TURN = 15.0
ASYMMETRIC_POSES = ("walking", "torso_twist", "waving", "left_leg_raised")
#: Scan-like noise: spread (metres) of the offset along the normal and across it.
NORMAL_NOISE = 0.002
TANGENT_NOISE = 0.001
#: Radius of the cut-out disc, as a share of √area.
HOLE_RADIUS = 0.2


@dataclass(frozen=True)
class Pair:
    """One source → target case with its ground truth (target input vertex → source vertex)."""

    family: str
    name: str
    source_vertices: np.ndarray
    source_faces: np.ndarray
    target_vertices: np.ndarray
    target_faces: np.ndarray
    truth: np.ndarray
    landmarks: np.ndarray  # (5, 2) source vertex, target vertex
    source_labels: np.ndarray  # body part of each source vertex (index into makehuman.part_names())
    target_labels: np.ndarray  # the true body part of each target vertex


def posed(subject_name: str, pose: str | None) -> np.ndarray:
    """Vertices of a subject (``"base"``: the bundled body) at rest (``pose`` None) or in a pose; subject
    ``"random"`` is the random body of the seed ``pose`` (:func:`bench.random_poses.random_body`)."""
    if subject_name == "random":
        return random_poses.random_body(int(pose), RANDOM_TURN)
    body = makehuman.load_body() if subject_name == "base" else subjects.subject_body(subjects.subject_named(subject_name))
    if pose is None:
        return np.array(body.vertices)
    return makehuman.pose_body(body, makehuman.POSES.get(pose) or makehuman.OTHER_POSES[pose])


def shuffled(vertices: np.ndarray, faces: np.ndarray, truth: np.ndarray, seed: int):
    """The same mesh with its vertices in a random order: ``(vertices, faces, truth)`` re-indexed."""
    order = np.random.default_rng(seed).permutation(len(vertices))
    new_index = np.empty_like(order)
    new_index[order] = np.arange(order.size)
    return vertices[order], new_index[faces], truth[order]


def landmark_pairs(truth: np.ndarray) -> np.ndarray:
    """The source landmarks and, for each, a target vertex whose truth is it (or the nearest by truth)."""
    marks = makehuman.landmarks()
    sources = np.array([marks[name] for name in LANDMARKS])
    body = makehuman.load_body()
    position = body.vertices
    true_positions = position[truth]
    targets = [int(np.argmin(np.linalg.norm(true_positions - position[s], axis=1))) for s in sources]
    return np.stack([sources, np.array(targets)], axis=1)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals ``n_i = Σ_{f ∋ i} (e1 × e2) / |…|``."""
    cross = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    normals = np.zeros_like(vertices)
    for corner in range(3):
        np.add.at(normals, faces[:, corner], cross)
    return normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)


def scan_noise(vertices: np.ndarray, faces: np.ndarray, seed: int) -> np.ndarray:
    """Vertices moved by N(0, NORMAL_NOISE) along the normal and N(0, TANGENT_NOISE) in each axis."""
    rng = np.random.default_rng(seed)
    normals = vertex_normals(vertices, faces)
    return vertices + normals * rng.normal(0.0, NORMAL_NOISE, (len(vertices), 1)) + rng.normal(0.0, TANGENT_NOISE, vertices.shape)


def kept_submesh(vertices: np.ndarray, faces: np.ndarray, keep: np.ndarray):
    """The vertices ``keep`` (bool) and the faces with all corners kept, re-indexed: ``(v, f, kept indices)``."""
    faces = faces[keep[faces].all(axis=1)]
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.ravel()] = True
    index = np.flatnonzero(used)
    new_index = -np.ones(len(vertices), dtype=np.int64)
    new_index[index] = np.arange(index.size)
    return vertices[index], new_index[faces], index


def edge_graph(vertices: np.ndarray, faces: np.ndarray):
    """Sparse edge-length graph of a triangle mesh."""
    from scipy.sparse import coo_matrix

    rows = faces[:, [0, 1, 2]].ravel()
    cols = faces[:, [1, 2, 0]].ravel()
    lengths = np.linalg.norm(vertices[rows] - vertices[cols], axis=1)
    return coo_matrix((lengths, (rows, cols)), shape=(len(vertices),) * 2).tocsr()


def cut(kind: str, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertices kept by a partial target: ``hole`` (a geodesic disc about the back of the chest) or ``hand``
    (the left hand's part removed)."""
    names, labels, _ = makehuman.body_part_segments()
    if kind == "hand":
        return labels != names.index("hand.L")
    chest = np.flatnonzero(labels == names.index("chest"))
    centre = int(chest[np.argmin(vertices[chest, 2])])  # the back (most backward chest vertex, body faces +Z)
    area = 0.5 * np.linalg.norm(np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]],
                                         vertices[faces[:, 2]] - vertices[faces[:, 0]]), axis=1).sum()
    distance = dijkstra(edge_graph(vertices, faces), directed=False, indices=centre)
    radius = HOLE_RADIUS * np.sqrt(area)
    while True:  # a hole, not a cut: the rest stays in one piece (a disc reaching round the neck would cut it)
        keep = distance > radius
        kept_faces = faces[keep[faces].all(axis=1)]
        if piece_count(len(vertices), kept_faces) == 1 or radius < 0.02 * np.sqrt(area):
            return keep
        radius *= 0.8


def piece_count(n_vertices: int, faces: np.ndarray) -> int:
    """Connected pieces of the used vertices of a triangle mesh."""
    from scipy.sparse.csgraph import connected_components

    graph = edge_graph(np.zeros((n_vertices, 3)) + np.arange(n_vertices)[:, None], faces)
    used = np.unique(faces)
    labels = connected_components(graph, directed=False)[1]
    return int(np.unique(labels[used]).size)


def remeshed(kind: str, vertices: np.ndarray, faces: np.ndarray):
    """A remeshed copy ``(vertices, faces, truth to the input vertices)`` by Blender (needs ``bpy``)."""
    from .remesh import largest_component, remesh

    if kind == "isotropic":
        new_vertices, new_faces = largest_component(*quadriflow(vertices, faces, target_faces=len(faces) // 2))
    elif kind == "voxel":
        new_vertices, new_faces = largest_component(*remesh(vertices, faces, "voxel", voxel_size=0.012))
    else:
        new_vertices, new_faces = largest_component(*remesh(vertices, faces, "decimate", ratio=0.5))
    truth, _ = makehuman.closest_vertex_map(new_vertices, vertices, faces)
    return new_vertices, new_faces, truth


def quadriflow(vertices: np.ndarray, faces: np.ndarray, target_faces: int, seed: int = 1):
    """Blender's QuadriFlow remesh (quads of near-uniform size), triangulated: ``(vertices, triangles)``."""
    import bpy

    from .remesh import _new_object, _triangles_of

    obj = _new_object(vertices, faces, "ib_quadriflow")
    try:
        with bpy.context.temp_override(active_object=obj, object=obj, selected_objects=[obj]):
            bpy.ops.object.quadriflow_remesh(
                target_faces=target_faces // 2, use_mesh_symmetry=False, use_preserve_sharp=False,
                use_preserve_boundary=False, seed=seed,
            )
        return _triangles_of(obj.data)
    finally:
        mesh = obj.data
        bpy.data.objects.remove(obj)
        bpy.data.meshes.remove(mesh)


def make_pair(family: str, source: tuple[str, str | None], target: tuple[str, str | None], change: str | None = None,
              seed: int = 0) -> Pair:
    """Build one pair: ``source``/``target`` are ``(subject, pose)``; ``change`` a remesh kind, a cut or ``noise``."""
    faces = makehuman.load_body().faces
    source_vertices = posed(*source)
    target_vertices = posed(*target)
    target_faces = faces
    truth = np.arange(len(target_vertices))
    if change in ("decimate", "voxel", "isotropic"):
        target_vertices, target_faces, truth = remeshed(change, target_vertices, faces)
    elif change in ("hole", "hand"):
        target_vertices, target_faces, kept = kept_submesh(target_vertices, faces, cut(change, target_vertices, faces))
        truth = kept
    elif change == "noise":
        target_vertices = scan_noise(target_vertices, faces, seed)
    target_vertices, target_faces, truth = shuffled(target_vertices, target_faces, truth, seed + 1000)
    name = f"{source[0]}:{source[1] or 'rest'} -> {target[0]}:{target[1] or 'rest'}" + (f" [{change}]" if change else "")
    labels = makehuman.body_part_segments()[1]
    return Pair(family, name, source_vertices, faces, target_vertices, target_faces, truth, landmark_pairs(truth),
                labels, labels[truth])


def sized_pair(size: int, source: tuple[str, str | None], target: tuple[str, str | None], seed: int = 0) -> Pair:
    """A pair of about ``size`` vertices a side with the same connectivity before the shuffle: the bundled
    body's vertex clusters (below 13K, :func:`bench.speed.vertex_clusters`), the body itself, or its
    Loop subdivision (above); each new vertex takes the part of the nearest body vertex at rest."""
    import trimesh
    from scipy.spatial import cKDTree

    from ib_addon.proxy import cluster_means
    from .speed import vertex_clusters

    body = makehuman.load_body()
    labels = makehuman.body_part_segments()[1]
    rest, faces = np.array(body.vertices), np.array(body.faces)
    meshes = [posed(*source), posed(*target)]
    if size < len(rest):
        cluster, faces = vertex_clusters(rest, body.faces, size)
        rest_fine = cluster_means(rest, cluster)
        meshes = [cluster_means(m, cluster) for m in meshes]
    elif size > len(rest):
        rest_fine, new_faces = trimesh.remesh.subdivide_loop(rest, faces)
        meshes = [np.asarray(trimesh.remesh.subdivide_loop(m, faces)[0]) for m in meshes]
        faces = np.asarray(new_faces)
    else:
        rest_fine = rest
    fine_labels = labels[cKDTree(rest).query(np.asarray(rest_fine), k=1)[1]]
    truth = np.arange(len(meshes[1]))
    target_vertices, target_faces, truth = shuffled(meshes[1], faces, truth, seed + 1000)
    marks = np.zeros((0, 2), dtype=np.int64)
    name = f"{len(meshes[0])} v: {source[0]}:{source[1] or 'rest'} -> {target[0]}:{target[1] or 'rest'}"
    return Pair("speed", name, meshes[0], faces, target_vertices, target_faces, truth, marks, fine_labels,
                fine_labels[truth])


def family_plans() -> dict[str, list[tuple]]:
    """Every family's pairs ``(family, source, target, change)``, in the order a run takes them."""
    names = [s.name for s in subjects.SUBJECTS]
    poses = POSE_NAMES[:5]
    plans: dict[str, list[tuple]] = {family: [] for family in FAMILIES + EXTRA_FAMILIES}
    for i, name in enumerate(names[::4]):  # 5 subjects, each in another pose
        plans["pose"].append(("pose", (name, None), (name, poses[i % 5]), None))
    for i, name in enumerate(names[1::2]):  # 10 subjects, poses in turn
        plans["subject"].append(("subject", ("base", None), (name, poses[i % 5]), None))
    for i, kind in enumerate(("decimate", "voxel", "isotropic") * 2):
        plans["remeshed"].append(("remeshed", ("base", None), (names[(3 * i + 1) % 20], poses[(i + 2) % 5]), kind))
    for i, kind in enumerate(("hole", "hand", "noise") * 2):
        plans["partial"].append(("partial", ("base", None), (names[(3 * i + 2) % 20], poses[(i + 1) % 5]), kind))
    for i in range(6):
        a, b = names[(5 * i + 3) % 20], names[(5 * i + 11) % 20]
        plans["nonrest"].append(("nonrest", (a, poses[i % 5]), (b, poses[(i + 2) % 5]), None))
    for i in range(12):  # two subjects, two of the asymmetric poses
        a, b = names[(7 * i + 2) % 20], names[(7 * i + 9) % 20]
        first, second = ASYMMETRIC_POSES[i % 4], ASYMMETRIC_POSES[(i + 1 + i // 4) % 4]
        if first == second:
            second = ASYMMETRIC_POSES[(i + 2) % 4]
        plans["asymmetric"].append(("asymmetric", (a, first), (b, second), None))
    for i in range(8):  # the arms folded on one side: at rest or posed on the other, either way round
        a, b, pose = names[(3 * i + 5) % 20], names[(3 * i + 13) % 20], poses[i % 5]
        folded, other = (a, "arms_folded"), [("base", None), (b, None), (b, pose), (b, pose)][i % 4]
        plans["folded"].append(("folded", *((other, folded) if i % 2 == 0 else (folded, other)), None))
    for i in range(12):  # random bodies: from the bundled body at rest or from another random body
        source = ("base", None) if i % 2 == 0 else ("random", str(RANDOM_SEED + 2 * i))
        change = ("decimate", "voxel", "isotropic")[i // 4] if i % 4 == 3 else None
        plans["random"].append(("random", source, ("random", str(RANDOM_SEED + 2 * i + 1)), change))
    return plans


def pair_plan(quick: bool, per_family: int = 4, families: tuple[str, ...] = FAMILIES) -> list[tuple]:
    """``(family, source, target, change)`` of the pairs to run: ``per_family`` of each of ``families`` (all
    when fewer), the families in turn so that a run cut short still has each; ``quick``: three pairs (pose,
    subject, nonrest) without Blender."""
    if quick:
        return [
            ("pose", ("old_man", None), ("old_man", "walking"), None),
            ("subject", ("base", None), ("girl_thin", "arms_up"), None),
            ("nonrest", ("man_heavy", "sitting"), ("woman_thin_tall", "waving"), None),
        ]
    plans = family_plans()
    return [plans[family][i] for i in range(per_family) for family in families if i < len(plans[family])]
