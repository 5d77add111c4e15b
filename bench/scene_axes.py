"""How often the scene's axes are read right off one body, by pose: the whole mesh's plane of symmetry and a posed
body's core.

``python -m bench scene_axes [--subjects N] [--random N] [--turn DEG]``

Every subject of :mod:`bench.subjects` (or the first N), at rest and in each pose of
:data:`bench.body_pairs.POSE_NAMES`, as :func:`bench.body_pairs.posed` builds them. MakeHuman's axes are lateral x,
up y and forward z. Printed per pose: the range of
:func:`ib_addon.correspondence.scene_axes.symmetry_gap`, how many meshes are symmetric as placed (a gap of at most
``SYMMETRIC_GAP``), how many of those give the right frame
(:func:`~ib_addon.correspondence.scene_axes.coordinate_frame`), and how many give the right frame from their core
(:func:`~ib_addon.correspondence.scene_axes.shape_core_frame`, None counting as not right).
Then ``--random`` bodies of :mod:`bench.random_poses` (seeds ``RANDOM_SEED`` onwards, turned by up to ``--turn``
degrees): how many core frames are right, none, or wrong.
"""

from __future__ import annotations

import argparse

import numpy as np

from ib_addon.correspondence import scene_axes
from ib_addon.shape import Shape

from . import makehuman, random_poses, subjects
from .body_pairs import POSE_NAMES, posed

#: MakeHuman's (lateral, up, forward) as rows of the identity.
TRUE_FRAME = np.eye(3)
#: The first seed of the random bodies.
RANDOM_SEED = 7000


def pose_figures(names: list[str], pose: str | None, faces: np.ndarray) -> dict:
    """The figures of one pose over the subjects ``names`` (module docstring)."""
    gaps, symmetric, by_plane, by_core = [], 0, 0, 0
    for name in names:
        shape = Shape(posed(name, pose), faces)
        points, mass = shape.mesh.vertices, shape.mass
        gap = scene_axes.symmetry_gap(points, mass)
        gaps.append(gap)
        if gap <= scene_axes.SYMMETRIC_GAP:
            symmetric += 1
            frame = scene_axes.coordinate_frame(points, mass)
            by_plane += int(frame is not None and np.array_equal(frame, TRUE_FRAME))
        core = scene_axes.shape_core_frame(shape)
        by_core += int(core is not None and np.array_equal(core, TRUE_FRAME))
    return {"meshes": len(names), "gap_min": min(gaps), "gap_max": max(gaps), "symmetric": symmetric,
            "right_by_plane": by_plane, "right_by_core": by_core}


def random_figures(count: int, turn: float, faces: np.ndarray) -> dict:
    """Core frames of ``count`` random bodies (:func:`bench.random_poses.random_body`): right, none and wrong."""
    tally = {"right": 0, "none": 0, "wrong": 0}
    for seed in range(RANDOM_SEED, RANDOM_SEED + count):
        core = scene_axes.shape_core_frame(Shape(random_poses.random_body(seed, turn), faces))
        tally["none" if core is None else "right" if np.array_equal(core, TRUE_FRAME) else "wrong"] += 1
    return tally


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench scene_axes", description=__doc__.split("\n")[0])
    parser.add_argument("--subjects", type=int, default=None, metavar="N", help="only the first N subjects")
    parser.add_argument("--random", type=int, default=200, metavar="N", help="random bodies (default 200; 0: none)")
    parser.add_argument("--turn", type=float, default=20.0, metavar="DEG",
                        help="the random bodies are turned about up by up to DEG degrees (default 20)")
    args = parser.parse_args(argv)
    names = [s.name for s in subjects.SUBJECTS][: args.subjects]
    faces = np.asarray(makehuman.load_body().faces)
    total = right = 0
    for pose in (None, *POSE_NAMES):
        f = pose_figures(names, pose, faces)
        total, right = total + f["meshes"], right + f["right_by_core"]
        print(f"{pose or 'rest':16s} gap {f['gap_min']:.3f}–{f['gap_max']:.3f}, symmetric {f['symmetric']}/{f['meshes']}"
              f" (right frame {f['right_by_plane']}), right frame from the core {f['right_by_core']}/{f['meshes']}",
              flush=True)
    print(f"core frames right: {right} of {total}")
    if args.random:
        tally = random_figures(args.random, args.turn, faces)
        print(f"random bodies turned up to {args.turn:g}°: core frames right {tally['right']}, none {tally['none']},"
              f" wrong {tally['wrong']} of {args.random}")
    return 0
