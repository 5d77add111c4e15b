"""Random subjects in random poses, turned a little about up: bodies no plan of the benchmark names.

A subject's six macro sliders are drawn uniformly (age from child to old,
height between 0.1 and 0.9). A pose bends the spine (twist about up within
±40°, forward −10° to 45°, sideways ±15°, each spread over its five bones),
turns the neck (±45°) and moves each arm and leg on its own: the upper arm
raised −35° (hanging) to 95° and swung −70° to 50°, the elbow bent −40° to
80° beyond rest, the thigh raised −80° to 25° and spread −3° to 20°, the knee
bent 0° to 100°. The whole body is then turned about up (y) through its
centroid by up to ``turn`` degrees either way. Everything is drawn from one
seeded generator, so a seed names a body.
"""

from __future__ import annotations

import numpy as np

from . import makehuman, subjects
from .makehuman import AXIS_X, AXIS_Y, AXIS_Z, ELBOW_HINGE_L, NECK_BONES, SPINE_BONES, mirrored, spread, turns


def random_subject(rng: np.random.Generator, name: str = "random") -> subjects.Subject:
    """A subject with its macro sliders drawn uniformly (module docstring)."""
    gender, age, muscle, weight, height, proportions = (
        rng.uniform(0, 1), rng.uniform(0.1875, 1.0), rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0.1, 0.9),
        rng.uniform(0, 1),
    )
    return subjects.Subject(name, float(gender), float(age), float(muscle), float(weight), float(height),
                            float(proportions))


def random_pose(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Bone rotations of a random pose (module docstring), for :func:`bench.makehuman.pose_body`."""
    twist = spread(SPINE_BONES, AXIS_Y, rng.uniform(-40, 40))
    bend = spread(SPINE_BONES, AXIS_X, rng.uniform(-10, 45))
    lean = spread(SPINE_BONES, AXIS_Z, rng.uniform(-15, 15))
    rotations = {bone: bend[bone] @ lean[bone] @ twist[bone] for bone in SPINE_BONES}
    rotations.update(spread(NECK_BONES, AXIS_Y, rng.uniform(-45, 45)))
    for side in ("L", "R"):
        limbs = {
            "upperarm01.L": turns((AXIS_Z, rng.uniform(-35, 95)), (AXIS_X, rng.uniform(-70, 50))),
            "lowerarm01.L": turns((ELBOW_HINGE_L, rng.uniform(-40, 80))),
            "upperleg01.L": turns((AXIS_X, rng.uniform(-80, 25)), (AXIS_Z, rng.uniform(-3, 20))),
            "lowerleg01.L": turns((AXIS_X, rng.uniform(0, 100))),
        }
        rotations.update(limbs if side == "L" else mirrored(limbs))
    return rotations


def turned_about_up(vertices: np.ndarray, angle_deg: float) -> np.ndarray:
    """The vertices turned by ``angle_deg`` about the up axis (y) through their centroid."""
    centre = vertices.mean(axis=0)
    return (vertices - centre) @ makehuman.rotation_matrix((0.0, 1.0, 0.0), angle_deg).T + centre


def random_body(seed: int, turn: float = 20.0) -> np.ndarray:
    """The vertices of the random subject in the random pose of ``seed``, turned by up to ``turn`` degrees."""
    rng = np.random.default_rng(seed)
    body = subjects.subject_body(random_subject(rng))
    posed = makehuman.pose_body(body, random_pose(rng))
    return turned_about_up(posed, rng.uniform(-turn, turn))
