"""Test, benchmark and demo data built from the bundled MakeHuman (CC0) body.

Frame and units of everything returned here: metres, right-handed,
**Y up, +Z forward (the body faces +Z), +X is the character's left**. The body
is the first 13380 vertices of ``data/makehuman/base.obj`` (decimetres in the
file, scaled by 0.1); vertex ``i`` of the returned body is vertex ``i`` of the
file, so indices into ``weights.default.json`` and ``rig.default.json`` apply
unchanged.

``notoes.obj`` is already in metres with the axes and origin of ``base.obj``
scaled to metres, so the transform that makes it overlap the body is the
identity: every notoes vertex coincides with a body vertex (measured distance
to the body surface: mean 1.9e-17 m, max 1.2e-16 m); only the connectivity
differs (toes removed, feet re-triangulated).

Run ``python -m bench.makehuman --out DIR`` to write the collection
described in :data:`COLLECTION_README`.
"""

from __future__ import annotations

import argparse
import json
import textwrap
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from ib_addon import io
from ib_addon.alignment import closest_points_on_triangles

from .paths import MAKEHUMAN_DATA

DATA_DIR = MAKEHUMAN_DATA
N_BODY_VERTICES = 13380
DECIMETRE = 0.1


# --------------------------------------------------------------------------
# OBJ input / output
# --------------------------------------------------------------------------


def read_obj(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The ``v`` and ``f`` lines of an OBJ file, vertex order kept, polygons as fans
    (:func:`ib_addon.io.read_obj` with ``fan=True``, the triangulation the bundled data was measured with).
    Returns ``(vertices (n, 3) float64, triangles (m, 3) int64)``, 0-based."""
    return io.read_obj(path, fan=True)


def write_obj(path: str | Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Write an OBJ with vertices in the given order (face indices 1-based)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64) + 1
    with open(path, "w", encoding="utf-8") as handle:
        handle.write("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in vertices))
        handle.write("".join("f " + " ".join(map(str, f)) + "\n" for f in faces))


# --------------------------------------------------------------------------
# The body: mesh, skin weights, rig
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Body:
    """The MakeHuman body at rest (metres, Y up, +Z forward, +X = left).

    Attributes:
        vertices: (13380, 3) rest positions.
        faces: (26756, 3) triangles (each quad of ``base.obj`` split in two).
        bone_names: the 163 bones, in ``rig.default.json`` order.
        bone_weights: (13380, 163) skin weights, rows sum to 1.
        bone_parents: (163,) index of each bone's parent, -1 for ``root``.
        bone_heads, bone_tails: (163, 3) joint positions.
    """

    vertices: np.ndarray
    faces: np.ndarray
    bone_names: tuple[str, ...]
    bone_weights: np.ndarray
    bone_parents: np.ndarray
    bone_heads: np.ndarray
    bone_tails: np.ndarray

    def bone_index(self, name: str) -> int:
        """Column of bone ``name`` in :attr:`bone_weights`."""
        return self.bone_names.index(name)


def read_json(name: str) -> dict:
    with open(DATA_DIR / name, encoding="utf-8") as handle:
        return json.load(handle)


def joint_position(spec: dict, vertices: np.ndarray, groups: dict) -> np.ndarray:
    """Position of a bone end given by its ``rig.default.json`` strategy."""
    strategy = spec["strategy"]
    if strategy == "CUBE":
        ranges = groups[spec["cube_name"]]
        indices = np.concatenate([np.arange(first, last + 1) for first, last in ranges])
        return vertices[indices].mean(axis=0)
    if strategy == "MEAN":
        return vertices[spec["vertex_indices"]].mean(axis=0)
    if strategy == "VERTEX":
        return vertices[spec["vertex_index"]]
    raise ValueError(f"unknown joint strategy {strategy!r}")


def _weight_matrix(weights: dict, bone_names: tuple[str, ...]) -> np.ndarray:
    """Dense (13380, n_bones) skin weights of the body vertices."""
    matrix = np.zeros((N_BODY_VERTICES, len(bone_names)))
    for column, name in enumerate(bone_names):
        pairs = np.asarray(weights.get(name, []), dtype=np.float64).reshape(-1, 2)
        on_body = pairs[:, 0] < N_BODY_VERTICES
        matrix[pairs[on_body, 0].astype(np.int64), column] = pairs[on_body, 1]
    return matrix


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@lru_cache(maxsize=1)
def load_body() -> Body:
    """Load the body, its skin weights and rig from ``data/makehuman`` (cached)."""
    all_vertices, triangles = read_obj(DATA_DIR / "base.obj")
    faces = triangles[(triangles < N_BODY_VERTICES).all(axis=1)]
    groups = read_json("basemesh_vertex_groups.json")
    rig = read_json("rig.default.json")
    bone_names = tuple(rig)
    parents = np.array(
        [bone_names.index(rig[b]["parent"]) if rig[b]["parent"] else -1 for b in bone_names]
    )
    heads = np.array([joint_position(rig[b]["head"], all_vertices, groups) for b in bone_names])
    tails = np.array([joint_position(rig[b]["tail"], all_vertices, groups) for b in bone_names])
    weights = _weight_matrix(read_json("weights.default.json")["weights"], bone_names)
    return Body(
        vertices=_read_only(all_vertices[:N_BODY_VERTICES] * DECIMETRE),
        faces=_read_only(faces),
        bone_names=bone_names,
        bone_weights=_read_only(weights),
        bone_parents=_read_only(parents),
        bone_heads=_read_only(heads * DECIMETRE),
        bone_tails=_read_only(tails * DECIMETRE),
    )


# --------------------------------------------------------------------------
# Linear blend skinning
# --------------------------------------------------------------------------


def rotation_matrix(axis, angle_deg: float) -> np.ndarray:
    """Rotation by ``angle_deg`` degrees about ``axis`` (right-hand rule)."""
    axis = np.asarray(axis, dtype=np.float64)
    x, y, z = axis / np.linalg.norm(axis)
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    angle = np.radians(angle_deg)
    return np.eye(3) + np.sin(angle) * cross + (1.0 - np.cos(angle)) * cross @ cross


def _as_matrix(rotation) -> np.ndarray:
    """A (3, 3) matrix from a matrix or an ``(axis, angle_deg)`` pair."""
    if isinstance(rotation, np.ndarray) and rotation.shape == (3, 3):
        return rotation
    axis, angle_deg = rotation
    return rotation_matrix(axis, angle_deg)


def _parents_first(parents: np.ndarray) -> list[int]:
    """Bone indices ordered so that every parent precedes its children."""
    depth = np.zeros(len(parents), dtype=np.int64)
    for bone in range(len(parents)):
        ancestor = parents[bone]
        while ancestor >= 0:
            depth[bone] += 1
            ancestor = parents[ancestor]
    return list(np.argsort(depth, kind="stable"))


def bone_transforms(body: Body, rotations: dict) -> tuple[np.ndarray, np.ndarray]:
    """World transforms ``x -> A[b] @ x + t[b]`` of every bone for a pose.

    ``rotations`` maps bone names to a (3, 3) matrix or ``(axis, angle_deg)``,
    the axis in the rest-pose world frame. Each bone rotates about its rest
    head, then follows its parent: ``G_b = G_parent o Rot_b(about head_b)``.
    Returns ``(A (n_bones, 3, 3), t (n_bones, 3))``.
    """
    unknown = set(rotations) - set(body.bone_names)
    if unknown:
        raise KeyError(f"unknown bones: {sorted(unknown)}")
    n_bones = len(body.bone_names)
    linear = np.tile(np.eye(3), (n_bones, 1, 1))
    offset = np.zeros((n_bones, 3))
    for bone in _parents_first(body.bone_parents):
        name = body.bone_names[bone]
        local = _as_matrix(rotations[name]) if name in rotations else np.eye(3)
        head = body.bone_heads[bone]
        local_offset = head - local @ head
        parent = body.bone_parents[bone]
        if parent < 0:
            linear[bone], offset[bone] = local, local_offset
        else:
            linear[bone] = linear[parent] @ local
            offset[bone] = linear[parent] @ local_offset + offset[parent]
    return linear, offset


def pose_body(body: Body, rotations: dict) -> np.ndarray:
    """Posed vertices by linear blend skinning (see :func:`bone_transforms`)."""
    linear, offset = bone_transforms(body, rotations)
    weights = body.bone_weights
    blended = (weights @ linear.reshape(-1, 9)).reshape(-1, 3, 3)
    return np.einsum("nij,nj->ni", blended, body.vertices) + weights @ offset


# --------------------------------------------------------------------------
# Pose library
# --------------------------------------------------------------------------

AXIS_X, AXIS_Y, AXIS_Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
# Left elbow hinge: normal of the plane of the rest upper arm and forearm
# (the rest elbow is already bent 47 degrees); positive angles bend further.
ELBOW_HINGE_L = (-0.761, -0.632, 0.149)
_MIRROR_X = np.diag([-1.0, 1.0, 1.0])


def turns(*pairs: tuple[tuple[float, float, float], float]) -> np.ndarray:
    """Rotation matrix applying ``(axis, angle_deg)`` pairs in the given order."""
    matrix = np.eye(3)
    for axis, angle_deg in pairs:
        matrix = rotation_matrix(axis, angle_deg) @ matrix
    return matrix


def mirrored(rotations: dict) -> dict:
    """The same rotations applied to the other side (mirror in the X = 0 plane)."""
    swap = {".L": ".R", ".R": ".L"}
    return {
        name[:-2] + swap[name[-2:]]: _MIRROR_X @ matrix @ _MIRROR_X
        for name, matrix in rotations.items()
    }


def _symmetric(left: dict) -> dict:
    """Left-side rotations plus their mirror image on the right side."""
    return {**left, **mirrored(left)}


def spread(bones: tuple[str, ...], axis, total_deg: float) -> dict:
    """Rotate a chain of bones about one axis, sharing ``total_deg`` evenly."""
    return {name: turns((axis, total_deg / len(bones))) for name in bones}


SPINE_BONES = ("spine05", "spine04", "spine03", "spine02", "spine01")
NECK_BONES = ("neck01", "neck02", "neck03", "head")
_ARM_DOWN_L = (AXIS_Z, -35.0)

POSES: dict[str, dict[str, np.ndarray]] = {
    "arms_down": _symmetric({"upperarm01.L": turns(_ARM_DOWN_L)}),
    "t_pose": _symmetric(
        {
            "upperarm01.L": turns((AXIS_Z, 50.0)),
            "lowerarm01.L": turns((ELBOW_HINGE_L, -40.0)),
        }
    ),
    "arms_up": _symmetric(
        {
            "clavicle.L": turns((AXIS_Z, 20.0)),
            "upperarm01.L": turns((AXIS_Z, 95.0)),
            "lowerarm01.L": turns((ELBOW_HINGE_L, -35.0)),
        }
    ),
    "arms_forward": _symmetric(
        {
            "upperarm01.L": turns(_ARM_DOWN_L, (AXIS_X, -80.0)),
            "lowerarm01.L": turns((ELBOW_HINGE_L, -40.0)),
        }
    ),
    "left_leg_raised": {
        "upperleg01.L": turns((AXIS_X, -70.0)),
        "lowerleg01.L": turns((AXIS_X, 60.0)),
        **_symmetric({"upperarm01.L": turns(_ARM_DOWN_L)}),
    },
    "right_knee_bent": {
        "upperleg01.R": turns((AXIS_X, 15.0)),
        "lowerleg01.R": turns((AXIS_X, 95.0)),
        **_symmetric({"upperarm01.L": turns((AXIS_Z, -20.0))}),
    },
    "torso_twist": {
        **spread(SPINE_BONES, AXIS_Y, 50.0),
        **_symmetric({"upperarm01.L": turns((AXIS_Z, -20.0))}),
    },
    "head_turned": {
        **spread(NECK_BONES, (0.2, 1.0, 0.0), 70.0),
        **_symmetric({"upperarm01.L": turns(_ARM_DOWN_L)}),
    },
    "walking": {
        "upperleg01.L": turns((AXIS_X, -25.0)),
        "lowerleg01.L": turns((AXIS_X, 5.0)),
        "upperleg01.R": turns((AXIS_X, 15.0)),
        "lowerleg01.R": turns((AXIS_X, 30.0)),
        "upperarm01.L": turns(_ARM_DOWN_L, (AXIS_X, 25.0)),
        **mirrored({"upperarm01.L": turns(_ARM_DOWN_L, (AXIS_X, -30.0))}),
        **spread(SPINE_BONES, AXIS_Y, -10.0),
    },
    "sitting": _symmetric(
        {
            "upperleg01.L": turns((AXIS_X, -80.0)),
            "lowerleg01.L": turns((AXIS_X, 85.0)),
            "upperarm01.L": turns(_ARM_DOWN_L, (AXIS_X, -20.0)),
            "lowerarm01.L": turns((ELBOW_HINGE_L, 10.0)),
        }
    ),
    "bend_forward": {
        **spread(SPINE_BONES, AXIS_X, 60.0),
        **_symmetric({"upperarm01.L": turns(_ARM_DOWN_L, (AXIS_X, -40.0))}),
    },
    "waving": {
        **mirrored(
            {
                "clavicle.L": turns((AXIS_Z, 15.0)),
                "upperarm01.L": turns((AXIS_Z, 95.0)),
                "lowerarm01.L": turns((ELBOW_HINGE_L, 50.0)),
            }
        ),
        "upperarm01.L": turns(_ARM_DOWN_L),
        **spread(NECK_BONES, AXIS_Y, -20.0),
    },
}

#: Arms folded in front of the chest, each hand beyond the body's plane of symmetry on the other side (the
#: hands pass through each other): limbs that cross the plane. Not in :data:`POSES` (the paper's poses).
ARMS_FOLDED: dict[str, np.ndarray] = _symmetric(
    {
        "upperarm01.L": turns(_ARM_DOWN_L, (AXIS_X, -70.0), (AXIS_Y, -45.0)),
        "lowerarm01.L": turns((ELBOW_HINGE_L, -80.0)),
    }
)
#: Poses of the benchmarks beyond :data:`POSES`.
OTHER_POSES: dict[str, dict[str, np.ndarray]] = {"arms_folded": ARMS_FOLDED}


def posed_collection(body: Body | None = None) -> list[tuple[str, np.ndarray]]:
    """``(name, posed vertices)`` for every pose of :data:`POSES`, in order."""
    body = body or load_body()
    return [(name, pose_body(body, rotations)) for name, rotations in POSES.items()]


# --------------------------------------------------------------------------
# Body-part segments
# --------------------------------------------------------------------------

# Part -> bone-name stems (a bone belongs to a part when its name without the
# ".L"/".R" side starts with one of the stems). Central parts take bones of
# any side (the face bones are sided); sided parts are expanded into ".L" and
# ".R" parts taking the bones of their own side.
CENTRAL_PARTS: dict[str, tuple[str, ...]] = {
    "head": (
        "head", "jaw", "eye", "levator", "oculi", "orbicularis", "oris",
        "risorius", "special", "temporalis", "tongue",
    ),
    "neck": ("neck",),
    "chest": ("spine01", "spine02", "breast", "clavicle"),
    "abdomen": ("spine03", "spine04"),
    "pelvis": ("spine05", "root", "pelvis"),
}
SIDED_PARTS: dict[str, tuple[str, ...]] = {
    "upper_arm": ("shoulder", "upperarm"),
    "forearm": ("lowerarm",),
    "hand": ("wrist", "metacarpal", "finger"),
    "thigh": ("upperleg",),
    "shin": ("lowerleg",),
    "foot": ("foot",),
    "toes": ("toe",),
}


def part_names() -> list[str]:
    """Names of the body parts: central ones, then each sided one .L and .R."""
    sided = [f"{stem}.{side}" for stem in SIDED_PARTS for side in "LR"]
    return [*CENTRAL_PARTS, *sided]


def part_of_bone(bone: str) -> str:
    """The body part a bone belongs to (see :data:`CENTRAL_PARTS`)."""
    stem, _, side = bone.partition(".")
    for part, prefixes in CENTRAL_PARTS.items():
        if stem.startswith(prefixes):
            return part
    for part, prefixes in SIDED_PARTS.items():
        if side and stem.startswith(prefixes):
            return f"{part}.{side}"
    raise KeyError(f"bone {bone!r} belongs to no body part")


def body_part_weights(body: Body | None = None) -> tuple[list[str], np.ndarray]:
    """Soft groups: each part's summed skin weight per vertex, clipped to [0, 1] (n × n_parts)."""
    body = body or load_body()
    names = part_names()
    bone_to_part = np.zeros((len(body.bone_names), len(names)))
    for bone, name in enumerate(body.bone_names):
        bone_to_part[bone, names.index(part_of_bone(name))] = 1.0
    return names, np.clip(body.bone_weights @ bone_to_part, 0.0, 1.0)


def body_part_segments(body: Body | None = None) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Segment the body into parts by dominant summed skin weight.

    Returns ``(part_names, labels (n,) int, indicator (n, n_parts) 0/1 float)``.
    """
    names, weights = body_part_weights(body)
    labels = np.argmax(weights, axis=1)
    return names, labels, np.eye(len(names))[labels]


# --------------------------------------------------------------------------
# Landmarks
# --------------------------------------------------------------------------

# Landmark -> body part it lies in (by construction, see :func:`landmarks`).
LANDMARK_PARTS: dict[str, str] = {
    "head_top": "head",
    "nose_tip": "head",
    "crotch": "pelvis",
    **{f"shoulder_top.{s}": f"upper_arm.{s}" for s in "LR"},
    **{f"hand_tip.{s}": f"hand.{s}" for s in "LR"},
    **{f"heel.{s}": f"foot.{s}" for s in "LR"},
    **{f"foot_tip.{s}": f"toes.{s}" for s in "LR"},
}


def landmarks(body: Body | None = None) -> dict[str, int]:
    """Anatomical landmarks as body vertex indices, by geometric rules.

    Each is the extreme vertex of one body part (see :data:`LANDMARK_PARTS`)
    along a direction, in the rest pose (Y up, +Z forward):
    ``head_top`` highest head vertex; ``nose_tip`` most forward head vertex;
    ``crotch`` lowest vertex on the mid-sagittal plane (``x = 0``);
    ``shoulder_top.*`` highest upper-arm vertex; ``hand_tip.*`` hand vertex
    farthest from the wrist joint; ``heel.*`` most backward foot vertex;
    ``foot_tip.*`` most forward toe vertex.
    """
    body = body or load_body()
    names, labels, _ = body_part_segments(body)
    x, y, z = body.vertices.T

    def extreme(part: str, score: np.ndarray) -> int:
        members = np.flatnonzero(labels == names.index(part))
        return int(members[np.argmax(score[members])])

    result = {
        "head_top": extreme("head", y),
        "nose_tip": extreme("head", z),
        "crotch": extreme("pelvis", np.where(np.abs(x) < 1e-6, -y, -np.inf)),
    }
    for side in "LR":
        wrist = body.bone_heads[body.bone_index(f"wrist.{side}")]
        result[f"shoulder_top.{side}"] = extreme(f"upper_arm.{side}", y)
        result[f"hand_tip.{side}"] = extreme(
            f"hand.{side}", np.linalg.norm(body.vertices - wrist, axis=1)
        )
        result[f"heel.{side}"] = extreme(f"foot.{side}", -z)
        result[f"foot_tip.{side}"] = extreme(f"toes.{side}", z)
    return result


# --------------------------------------------------------------------------
# Closest points on a triangle mesh (ground truth across connectivities)
# --------------------------------------------------------------------------


def _closest_on_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Closest point to ``p[i]`` on triangle ``(a[i], b[i], c[i])``, row-wise: the barycentric weights of
    :func:`ib_addon.alignment.closest_points_on_triangles` applied to the corners."""
    weights = closest_points_on_triangles(p, a, b, c)
    return weights[:, :1] * a + weights[:, 1:2] * b + weights[:, 2:] * c


def _candidate_pairs(
    points: np.ndarray, triangles: np.ndarray, groups: int = 8
) -> tuple[np.ndarray, np.ndarray]:
    """(point, triangle) pairs that may hold each point's closest surface point.

    ``d0``, a point's distance to the nearest corner, bounds its distance to
    the surface; a triangle with circumscribing radius ``R`` about its
    centroid can only be closer if its centroid lies within ``d0 + R``.
    Triangles are grouped by ``R`` so that large ones do not widen the search
    around small ones; no candidate is missed.
    """
    centroids = triangles.mean(axis=1)
    radii = np.linalg.norm(triangles - centroids[:, None], axis=2).max(axis=1)
    bound = cKDTree(triangles.reshape(-1, 3)).query(points)[0]
    owners, candidates = [], []
    for group in np.array_split(np.argsort(radii), groups):
        if len(group) == 0:
            continue
        reach = bound + radii[group].max() * (1 + 1e-9) + 1e-12
        neighbours = cKDTree(centroids[group]).query_ball_point(points, reach)
        counts = np.fromiter(map(len, neighbours), dtype=np.int64, count=len(points))
        owners.append(np.repeat(np.arange(len(points)), counts))
        candidates.append(group[np.concatenate(neighbours).astype(np.int64)])
    return np.concatenate(owners), np.concatenate(candidates)


def closest_surface_points(
    points: np.ndarray, vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact closest points of ``points`` on the mesh ``(vertices, faces)``.

    Returns ``(closest (m, 3), face index (m,), distance (m,))``.
    """
    points = np.asarray(points, dtype=np.float64)
    triangles = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    owner, candidate = _candidate_pairs(points, triangles)
    tri = triangles[candidate]
    closest = _closest_on_triangles(points[owner], tri[:, 0], tri[:, 1], tri[:, 2])
    distance = np.linalg.norm(closest - points[owner], axis=1)
    distance[~np.isfinite(distance)] = np.inf
    order = np.lexsort((distance, owner))
    best = order[np.searchsorted(owner[order], np.arange(len(points)))]
    return closest[best], candidate[best], distance[best]


def closest_vertex_map(
    points: np.ndarray, vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Ground-truth correspondence of ``points`` to the mesh vertices.

    For each point: its closest point on the surface, then the nearest
    corner of that triangle. Returns ``(vertex index (m,), distance (m,))``,
    the distance being from the point to the surface.
    """
    closest, face, distance = closest_surface_points(points, vertices, faces)
    corners = np.asarray(faces)[face]
    gap = np.linalg.norm(np.asarray(vertices)[corners] - closest[:, None], axis=2)
    return corners[np.arange(len(corners)), np.argmin(gap, axis=1)], distance


# --------------------------------------------------------------------------
# The re-topologised body
# --------------------------------------------------------------------------


def load_notoes() -> tuple[np.ndarray, np.ndarray]:
    """``notoes.obj`` (12272 vertices) in the frame of :func:`load_body`.

    The file is already in metres with the axes and origin of ``base.obj``
    scaled to metres, so the aligning transform is the identity.
    """
    return read_obj(DATA_DIR / "notoes.obj")


def ground_truth_p2p_to_body(
    vertices: np.ndarray, body: Body | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Body vertex corresponding to each of ``vertices`` (closest point rule).

    Returns ``(p2p (m,), residual distance to the body surface (m,))``.
    """
    body = body or load_body()
    return closest_vertex_map(vertices, body.vertices, body.faces)


# --------------------------------------------------------------------------
# The collection on disk
# --------------------------------------------------------------------------

COLLECTION_README = """\
MakeHuman body test collection (CC0 body; notoes.obj Apache-2.0, from anny).
Units metres, Y up, +Z forward, +X = the character's left. All OBJ files are
triangle meshes; OBJ vertex order is the array order used below.

rest.obj                 the body at rest: 13380 vertices (vertex i = vertex
                         i of MakeHuman base.obj), 26756 triangles.
pose_<name>.obj          the body posed by linear blend skinning, same
                         vertices and triangles as rest.obj: the ground truth
                         rest -> pose is the identity (poses listed below).
notoes.obj               the body re-topologised without toes (12272 vertices),
                         already aligned (identity transform).
notoes_p2p.npy           int64 (12272,): rest vertex for each notoes vertex.
posed_remeshed.obj       pose "{remesh_pose}", voxel-remeshed (voxel {voxel} m),
                         largest component, triangulated: {remesh_vertices}
                         vertices, a different connectivity.
posed_remeshed_p2p.npy   int64: rest vertex for each posed_remeshed vertex.
segments.npz             one float array per body part, one 0/1 value per rest
                         vertex (each vertex in exactly one part).
skin_weights.npz         one float array per bone with weight on the body, one
                         weight per rest vertex (rows sum to 1).
landmarks.txt            lines "source_index target_index" for rest -> pose
                         (identical indices), landmarks in the order below.

Ground truth across connectivities: closest point on the rest (or posed)
surface, then the nearest corner of that triangle.

{lists}
"""


def _wrapped_list(title: str, items) -> str:
    """``title: a, b, c`` wrapped to 78 columns."""
    return textwrap.fill(f"{title}: " + ", ".join(items), width=78, subsequent_indent="    ")


def _write_posed(out: Path, body: Body) -> dict[str, np.ndarray]:
    """Write ``rest.obj`` and every ``pose_<name>.obj``; return the poses."""
    write_obj(out / "rest.obj", body.vertices, body.faces)
    posed = dict(posed_collection(body))
    for name, vertices in posed.items():
        write_obj(out / f"pose_{name}.obj", vertices, body.faces)
    return posed


def _write_notoes(out: Path, body: Body) -> np.ndarray:
    """Write ``notoes.obj`` and its ground truth; return the residuals."""
    vertices, faces = load_notoes()
    p2p, residual = ground_truth_p2p_to_body(vertices, body)
    write_obj(out / "notoes.obj", vertices, faces)
    np.save(out / "notoes_p2p.npy", p2p)
    return residual


def _write_remeshed(
    out: Path, posed: np.ndarray, faces: np.ndarray, voxel_size: float
) -> dict[str, float]:
    """Write ``posed_remeshed.obj`` and its ground truth; return its statistics."""
    from .remesh import component_count, genus, remeshed_copy

    start = time.perf_counter()
    vertices, new_faces, p2p = remeshed_copy(posed, faces, mode="voxel", voxel_size=voxel_size)
    seconds = time.perf_counter() - start
    write_obj(out / "posed_remeshed.obj", vertices, new_faces)
    np.save(out / "posed_remeshed_p2p.npy", p2p)
    return {
        "remeshed_vertices": len(vertices),
        "remeshed_components": component_count(len(vertices), new_faces),
        "remeshed_genus": genus(len(vertices), new_faces),
        "remesh_seconds": seconds,
    }


def _write_vertex_data(out: Path, body: Body) -> tuple[list[str], list[str]]:
    """Write segments, skin weights and landmarks; return part and landmark names."""
    names, _, indicator = body_part_segments(body)
    np.savez_compressed(out / "segments.npz", **dict(zip(names, indicator.T)))
    used = body.bone_weights.any(axis=0)
    bones = np.array(body.bone_names)[used]
    np.savez_compressed(out / "skin_weights.npz", **dict(zip(bones, body.bone_weights[:, used].T)))
    marks = landmarks(body)
    (out / "landmarks.txt").write_text("".join(f"{i} {i}\n" for i in marks.values()))
    return names, list(marks)


REMESH_POSE = "sitting"
REMESH_VOXEL_SIZE = 0.015


def write_collection(
    out_dir: str | Path, remesh_pose: str = REMESH_POSE, voxel_size: float = REMESH_VOXEL_SIZE
) -> dict[str, float]:
    """Write the test collection (see :data:`COLLECTION_README`) to ``out_dir``.

    Returns measurements: notoes residuals (metres), remeshed vertex count,
    components and genus, seconds spent remeshing and in total.
    """
    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    body = load_body()
    posed = _write_posed(out, body)
    residual = _write_notoes(out, body)
    remeshed = _write_remeshed(out, posed[remesh_pose], body.faces, voxel_size)
    part_list, landmark_list = _write_vertex_data(out, body)
    lists = [
        _wrapped_list("Poses", POSES),
        _wrapped_list("Body parts", part_list),
        _wrapped_list("Landmarks (landmarks.txt order)", landmark_list),
    ]
    (out / "README.txt").write_text(
        COLLECTION_README.format(
            remesh_pose=remesh_pose,
            voxel=voxel_size,
            remesh_vertices=remeshed["remeshed_vertices"],
            lists="\n".join(lists),
        )
    )
    return {
        "notoes_residual_mean": float(residual.mean()),
        "notoes_residual_max": float(residual.max()),
        **remeshed,
        "total_seconds": time.perf_counter() - start,
    }


def main(argv: list[str] | None = None) -> None:
    """Command line: ``python -m bench.makehuman --out DIR``."""
    parser = argparse.ArgumentParser(description="Write the MakeHuman test collection.")
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--remesh-pose", default=REMESH_POSE, choices=list(POSES))
    parser.add_argument("--voxel-size", type=float, default=REMESH_VOXEL_SIZE, help="metres")
    args = parser.parse_args(argv)
    summary = write_collection(args.out, args.remesh_pose, args.voxel_size)
    for key, value in summary.items():
        print(f"{key}: {value:.6g}")


if __name__ == "__main__":
    main()
