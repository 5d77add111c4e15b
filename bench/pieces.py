"""``python -m bench pieces``: meshes in several pieces, the MakeHuman base mesh with its helpers.

``base.obj`` holds the body and 153 helper pieces (eyes, eyelashes, teeth,
tongue, joint cubes, clothes proxies), all with skin weights. Cases:

- **whole**: the whole mesh; the approximation error (eq. 14) of its 163
  bone groups and 19 body-part groups, and the transfer of the parts to
  the mesh posed by its own weights (identity map);
- **face**: the body with eyes, eyelashes, teeth and tongue (10 pieces),
  posed the same way (identity map);
- **whole to notoes** (skipped by ``--quick``): the whole mesh as in its
  file (decimetres) to ``notoes.obj`` (the body re-topologised, metres)
  through the automatic map, and posed through the intrinsic map;
  body-part labels (truth by closest point);
- **retopologised** (skipped by ``--quick``): from the face character to
  ``notoes.obj`` (the body re-topologised, bone weights by closest point)
  with the same pieces, posed, through the intrinsic map; bone labels on
  the body and on the pieces;
- **body to face** (skipped by ``--quick``): the body alone to the face
  character posed, through the intrinsic map: pieces only the target has.

Label accuracy is the share of target vertices whose strongest group is
the right one (area-weighted in brackets).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from ib_addon.settings import Settings
from ib_addon.shape import Shape
from ib_addon.transfer import approximate_groups, transfer_groups
from . import makehuman as mh

#: The face character's pieces besides the body (names of ``basemesh_vertex_groups.json``).
FACE_PIECES = (
    "helper-tongue", "helper-l-eye", "helper-r-eye", "helper-l-eyelashes-1", "helper-l-eyelashes-2",
    "helper-r-eyelashes-1", "helper-r-eyelashes-2", "helper-upper-teeth", "helper-lower-teeth",
)


class Character:
    """Vertices (metres), triangles and bone weights (rows sum to 1) of some of ``base.obj``'s vertices."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, weights: np.ndarray, pieces_from: int):
        self.vertices, self.faces, self.weights = vertices, faces, weights
        self.pieces_from = pieces_from  # vertices from here on are on the helper pieces

    def posed(self, pose: str) -> np.ndarray:
        """The vertices posed by linear blend skinning with their own weights."""
        linear, offset = mh.bone_transforms(mh.load_body(), mh.POSES[pose])
        blended = (self.weights @ linear.reshape(-1, 9)).reshape(-1, 3, 3)
        return np.einsum("nij,nj->ni", blended, self.vertices) + self.weights @ offset


def base_mesh_weights(count: int) -> np.ndarray:
    """Skin weights of all ``base.obj`` vertices (count × bones, in the rig's bone order)."""
    names = mh.load_body().bone_names
    table = json.loads((mh.DATA_DIR / "weights.default.json").read_text(encoding="utf-8"))["weights"]
    weights = np.zeros((count, len(names)))
    for column, name in enumerate(names):
        pairs = np.asarray(table.get(name, []), dtype=np.float64).reshape(-1, 2)
        weights[pairs[:, 0].astype(np.int64), column] = pairs[:, 1]
    return weights


def character(pieces: tuple[str, ...] | None) -> Character:
    """The body and the named helper pieces (None: every vertex of ``base.obj``)."""
    vertices, triangles = mh.read_obj(mh.DATA_DIR / "base.obj")
    weights = base_mesh_weights(vertices.shape[0])
    if pieces is None:
        keep = np.arange(vertices.shape[0])
    else:
        ranges = json.loads((mh.DATA_DIR / "basemesh_vertex_groups.json").read_text(encoding="utf-8"))
        helper = [np.arange(first, last + 1) for name in pieces for first, last in ranges[name]]
        keep = np.unique(np.concatenate([np.arange(mh.N_BODY_VERTICES)] + helper))
    renumber = np.full(vertices.shape[0], -1)
    renumber[keep] = np.arange(keep.size)
    faces = renumber[triangles[(renumber[triangles] >= 0).all(axis=1)]]
    kept = weights[keep]
    return Character(vertices[keep] * mh.DECIMETRE, faces, kept / kept.sum(axis=1, keepdims=True), mh.N_BODY_VERTICES)


def part_weights(weights: np.ndarray) -> tuple[list[str], np.ndarray]:
    """Bone weights summed into the body parts of :func:`makehuman.part_of_bone`."""
    names = mh.load_body().bone_names
    parts = sorted({mh.part_of_bone(b) for b in names})
    matrix = np.zeros((weights.shape[0], len(parts)))
    for column, bone in enumerate(names):
        matrix[:, parts.index(mh.part_of_bone(bone))] += weights[:, column]
    return parts, matrix


def bone_groups(weights: np.ndarray) -> dict[str, np.ndarray]:
    names = mh.load_body().bone_names
    return {name: weights[:, j] for j, name in enumerate(names) if weights[:, j].any()}


def label_accuracy(result, names: list[str], truth: np.ndarray, mass: np.ndarray, where: np.ndarray) -> str:
    """``share (area share)`` of ``where``'s vertices whose strongest output group is ``truth``."""
    order = [result.names.index(name) for name in names]
    right = (np.argmax(result.weights[:, order], axis=1) == truth)[where]
    area = mass[where]
    return f"{right.mean():.4f} ({area[right].sum() / area.sum():.4f})"


def median_error(result) -> float:
    return float(np.median([g["approximation_error"] for g in result.report["groups"].values()]))


def run_identity(label: str, figure: Character, pose: str, rules) -> None:
    source, target = Shape(figure.vertices, figure.faces), Shape(figure.posed(pose), figure.faces)
    parts, matrix = part_weights(figure.weights)
    bones = approximate_groups(source, bone_groups(figure.weights), Settings())
    approximated = approximate_groups(source, dict(zip(parts, matrix.T)), Settings())
    print(f"{label}: {figure.vertices.shape[0]} vertices, {approximated.report.get('piece_atoms', 0)} piece atoms; "
          f"eq. 14 median over {len(bones.names)} bone groups {median_error(bones):.4f}, "
          f"over {len(parts)} part groups {median_error(approximated):.4f}")
    on_pieces = np.arange(figure.vertices.shape[0]) >= figure.pieces_from
    for rule in rules:
        start = time.perf_counter()
        result = transfer_groups(source, target, dict(zip(parts, matrix.T)), Settings(output_rule=rule), map_mode="identity")
        truth, mass = np.argmax(matrix, axis=1), target.input_mass
        print(f"  -> posed {pose} (identity), rule {rule}: part labels {label_accuracy(result, parts, truth, mass, np.ones_like(on_pieces))}, "
              f"on the helper pieces {label_accuracy(result, parts, truth, mass, on_pieces)}; {time.perf_counter() - start:.1f} s")


def run_retopologised(pose: str, rules) -> None:
    face = character(FACE_PIECES)
    body_vertices, body_faces = mh.load_notoes()
    nearest, _ = mh.ground_truth_p2p_to_body(body_vertices)
    helpers = np.arange(face.pieces_from, face.vertices.shape[0])
    helper_faces = face.faces[(face.faces >= face.pieces_from).all(axis=1)] - face.pieces_from + body_vertices.shape[0]
    target = Character(
        np.concatenate([body_vertices, face.vertices[helpers]]),
        np.concatenate([body_faces, helper_faces]),
        np.concatenate([face.weights[nearest], face.weights[helpers]]),
        body_vertices.shape[0],
    )
    source_shape, target_shape = Shape(face.vertices, face.faces), Shape(target.posed(pose), target.faces)
    groups = bone_groups(face.weights)
    names = list(groups)
    columns = [mh.load_body().bone_names.index(name) for name in names]
    truth = np.argmax(target.weights[:, columns], axis=1)
    on_pieces = np.arange(target.vertices.shape[0]) >= target.pieces_from
    mass = target_shape.input_mass
    for rule in rules:
        start = time.perf_counter()
        result = transfer_groups(source_shape, target_shape, groups, Settings(output_rule=rule), map_mode="intrinsic")
        print(f"face -> notoes.obj + the same pieces, posed {pose} (intrinsic), rule {rule}: bone labels on the body "
              f"{label_accuracy(result, names, truth, mass, ~on_pieces)}, on the pieces "
              f"{label_accuracy(result, names, truth, mass, on_pieces)}; {time.perf_counter() - start:.1f} s")


def run_whole_to_notoes(pose: str, rules) -> None:
    """The whole base mesh to ``notoes.obj`` (metres): as in its file (decimetres) through the automatic map,
    and posed through the intrinsic map; body-part labels."""
    whole = character(None)
    body_vertices, body_faces = mh.load_notoes()
    nearest, _ = mh.ground_truth_p2p_to_body(body_vertices)
    parts, matrix = part_weights(whole.weights)
    target = Shape(body_vertices, body_faces)
    truth = np.argmax(matrix[nearest], axis=1)
    everywhere = np.ones(body_vertices.shape[0], dtype=bool)
    cases = (
        ("whole base mesh (decimetres)", whole.vertices / mh.DECIMETRE, "auto"),
        (f"whole base mesh posed {pose}", whole.posed(pose), "intrinsic"),
    )
    for label, vertices, mode in cases:
        source = Shape(vertices, whole.faces)
        for rule in rules:
            start = time.perf_counter()
            result = transfer_groups(source, target, dict(zip(parts, matrix.T)), Settings(output_rule=rule), map_mode=mode)
            print(f"{label} -> notoes.obj (metres), map {mode} ({result.report['map']['mode']}), rule {rule}: "
                  f"part labels {label_accuracy(result, parts, truth, target.input_mass, everywhere)}; {time.perf_counter() - start:.1f} s")


def run_body_to_face(pose: str, rules) -> None:
    """The body alone to the face character posed (intrinsic map): pieces only the target has; body-part labels."""
    face = character(FACE_PIECES)
    parts, matrix = part_weights(face.weights)
    body_faces = face.faces[(face.faces < face.pieces_from).all(axis=1)]
    source, target = Shape(face.vertices[: face.pieces_from], body_faces), Shape(face.posed(pose), face.faces)
    truth = np.argmax(matrix, axis=1)
    on_pieces = np.arange(face.vertices.shape[0]) >= face.pieces_from
    for rule in rules:
        start = time.perf_counter()
        groups = dict(zip(parts, matrix[: face.pieces_from].T))
        result = transfer_groups(source, target, groups, Settings(output_rule=rule), map_mode="intrinsic")
        print(f"body alone -> face character posed {pose} (intrinsic), rule {rule}: part labels on the body "
              f"{label_accuracy(result, parts, truth, target.input_mass, ~on_pieces)}, on the pieces "
              f"{label_accuracy(result, parts, truth, target.input_mass, on_pieces)}; {time.perf_counter() - start:.1f} s")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench pieces", description=__doc__.split("\n")[0])
    parser.add_argument("--pose", default="walking", choices=sorted(mh.POSES))
    parser.add_argument("--rules", nargs="+", default=["ib", "hybrid"], choices=["ib", "hybrid", "pointmap"])
    parser.add_argument("--quick", action="store_true", help="skip the retopologised case (intrinsic map)")
    args = parser.parse_args(argv)
    run_identity("whole base mesh", character(None), args.pose, args.rules)
    run_identity("face character", character(FACE_PIECES), args.pose, args.rules)
    if not args.quick:
        run_whole_to_notoes(args.pose, args.rules)
        run_retopologised(args.pose, args.rules)
        run_body_to_face(args.pose, args.rules)
    return 0


if __name__ == "__main__":
    main()
