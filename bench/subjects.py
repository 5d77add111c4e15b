"""Other subjects of the bundled MakeHuman body, blended from its macro targets (CC0).

A macro target (``data/makehuman/targets/macrodetails/*.target.gz``, gzip
text) lists ``vertex dx dy dz`` lines: offsets of vertices of ``base.obj``
(decimetres). A subject is the base mesh plus a weighted sum of targets,

    x_subject = x_base + Σ_t w_t · d_t,

with the weights given by MakeHuman's blending rules (``macro.json``): each
slider value v in a part ``[lowest, highest]`` of slider s gives its ``high``
end the weight ``(v - lowest) / (highest - lowest)`` (clipped to [0, 1]) and
its ``low`` end the rest; a target named by one end of each slider of a
combination gets the product of those ends' weights. Combinations used here:
``universal-<gender>-<age>-<muscle>-<weight>`` (all four sliders) and
``caucasian-<gender>-<age>`` (gender and age, race fixed); height and
proportions are blended only on their young, average-muscle,
average-weight targets (``<gender>-young-averagemuscle-averageweight-*``,
weighted by gender alone), the subset bundled.

The rig moves with the body: the joint cubes and vertices that place each
bone (``rig.default.json``) are displaced by the same targets, so every
subject gets its own skeleton and can be posed with the shared skin weights
(:func:`subject_body`). All subjects keep ``base.obj``'s vertex order, so the
ground truth between two of them is the identity.
"""

from __future__ import annotations

import gzip
import json
from dataclasses import dataclass, replace
from functools import lru_cache
from itertools import product

import numpy as np

from . import makehuman

TARGETS_DIR = makehuman.DATA_DIR / "targets" / "macrodetails"
BASE_VERTEX_COUNT = 19158


@dataclass(frozen=True)
class Subject:
    """Macro slider values of one subject, each in [0, 1] (MakeHuman's own scales).

    ``gender`` 0 female, 1 male; ``age`` 0.1875 child, 0.5 young (25 years),
    1 old (90 years); ``muscle`` and ``weight`` 0 minimum, 0.5 average, 1
    maximum; ``height`` and ``proportions`` 0.5 neutral.
    """

    name: str
    gender: float = 0.5
    age: float = 0.5
    muscle: float = 0.5
    weight: float = 0.5
    height: float = 0.5
    proportions: float = 0.5


@lru_cache(maxsize=1)
def macro_rules() -> dict:
    """``macro.json``: the slider parts and the combinations."""
    with open(TARGETS_DIR / "macro.json", encoding="utf-8") as handle:
        return json.load(handle)


def slider_weights(slider: str, value: float) -> dict[str, float]:
    """Weights of the named ends of ``slider`` at ``value`` (the part holding it; other ends 0).

    In the part ``[lowest, highest]`` holding v: ``high`` gets
    ``t = clip((v - lowest) / (highest - lowest), 0, 1)`` and ``low`` gets ``1 - t``;
    an end named ``""`` (the neutral body) carries no target.
    """
    if not 0.0 <= value <= 1.0:
        raise ValueError(f"{slider} must lie in [0, 1], got {value}")
    parts = macro_rules()["macrotargets"][slider]["parts"]
    part = next(p for p in parts if value <= p["highest"])
    t = float(np.clip((value - part["lowest"]) / (part["highest"] - part["lowest"]), 0.0, 1.0))
    weights = {}
    for end, share in ((part["low"], 1.0 - t), (part["high"], t)):
        if end:
            weights[end] = weights.get(end, 0.0) + share
    return weights


def target_weights(subject: Subject) -> dict[str, float]:
    """Relative target path → weight for a subject (products of :func:`slider_weights`)."""
    gender = slider_weights("gender", subject.gender)
    age = slider_weights("age", subject.age)
    muscle = slider_weights("muscle", subject.muscle)
    weight = slider_weights("weight", subject.weight)
    result: dict[str, float] = {}
    for (g, wg), (a, wa), (m, wm), (w, ww) in product(gender.items(), age.items(), muscle.items(), weight.items()):
        result[f"universal-{g}-{a}-{m}-{w}.target.gz"] = wg * wa * wm * ww
    for (g, wg), (a, wa) in product(gender.items(), age.items()):
        result[f"caucasian-{g}-{a}.target.gz"] = result.get(f"caucasian-{g}-{a}.target.gz", 0.0) + wg * wa
    for folder, slider, value in (("height", "height", subject.height), ("proportions", "proportions", subject.proportions)):
        for end, share in slider_weights(slider, value).items():
            for g, wg in gender.items():
                result[f"{folder}/{g}-young-averagemuscle-averageweight-{end}.target.gz"] = wg * share
    return {path: w for path, w in result.items() if w > 1e-9}


@lru_cache(maxsize=None)
def read_target(path: str) -> tuple[np.ndarray, np.ndarray]:
    """``(vertex indices (m,), offsets (m, 3) in decimetres)`` of one target file (cached)."""
    full = TARGETS_DIR / path
    if not full.is_file():
        raise FileNotFoundError(f"macro target {path} is not bundled in {TARGETS_DIR}")
    with gzip.open(full, "rt", encoding="utf-8") as handle:
        rows = [line.split() for line in handle if line.strip() and not line.startswith("#")]
    if not rows:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3))
    table = np.asarray(rows, dtype=np.float64)
    return table[:, 0].astype(np.int64), table[:, 1:4]


def subject_offsets(subject: Subject) -> np.ndarray:
    """Σ_t w_t · d_t over the whole base mesh (19158 × 3, decimetres)."""
    offsets = np.zeros((BASE_VERTEX_COUNT, 3))
    for path, weight in target_weights(subject).items():
        index, delta = read_target(path)
        np.add.at(offsets, index, weight * delta)
    return offsets


@lru_cache(maxsize=1)
def _base_mesh() -> np.ndarray:
    return makehuman.read_obj(makehuman.DATA_DIR / "base.obj")[0]


def subject_body(subject: Subject) -> makehuman.Body:
    """The body of a subject (metres, the frame of :func:`makehuman.load_body`) with its own joints.

    The body vertices and the rig's joint cubes and vertices are all moved
    by :func:`subject_offsets`; faces and skin weights stay the bundled ones.
    """
    body = makehuman.load_body()
    moved = _base_mesh() + subject_offsets(subject)
    groups = makehuman.read_json("basemesh_vertex_groups.json")
    rig = makehuman.read_json("rig.default.json")
    heads = np.array([makehuman.joint_position(rig[b]["head"], moved, groups) for b in body.bone_names])
    tails = np.array([makehuman.joint_position(rig[b]["tail"], moved, groups) for b in body.bone_names])
    return replace(
        body,
        vertices=moved[: makehuman.N_BODY_VERTICES] * makehuman.DECIMETRE,
        bone_heads=heads * makehuman.DECIMETRE,
        bone_tails=tails * makehuman.DECIMETRE,
    )


def _subject_grid() -> list[Subject]:
    """The benchmark's subjects: child to old, thin to heavy, weak to strong, female to male, short to tall."""
    rows = [
        # name, gender, age, muscle, weight, height, proportions
        ("girl_thin", 0.0, 0.1875, 0.5, 0.0, 0.5, 0.5),
        ("boy_heavy", 1.0, 0.1875, 0.5, 1.0, 0.5, 0.5),
        ("girl_strong", 0.0, 0.3, 1.0, 0.5, 0.5, 0.5),
        ("boy_teen", 1.0, 0.4, 0.3, 0.3, 0.5, 0.5),
        ("woman", 0.0, 0.5, 0.5, 0.5, 0.5, 0.5),
        ("man", 1.0, 0.5, 0.5, 0.5, 0.5, 0.5),
        ("woman_heavy", 0.0, 0.5, 0.2, 1.0, 0.5, 0.5),
        ("man_heavy", 1.0, 0.5, 0.3, 1.0, 0.5, 0.5),
        ("woman_thin_tall", 0.0, 0.5, 0.3, 0.0, 0.8, 0.5),
        ("man_thin_short", 1.0, 0.5, 0.2, 0.0, 0.0, 0.5),
        ("woman_athlete", 0.1, 0.55, 1.0, 0.2, 0.6, 1.0),
        ("man_athlete", 0.9, 0.55, 1.0, 0.6, 0.6, 1.0),
        ("woman_uncommon", 0.2, 0.6, 0.5, 0.7, 0.3, 0.0),
        ("man_uncommon", 0.8, 0.6, 0.5, 0.3, 0.6, 0.0),
        ("androgynous", 0.5, 0.5, 0.6, 0.4, 0.5, 0.5),
        ("woman_middle", 0.0, 0.75, 0.4, 0.8, 0.4, 0.5),
        ("man_middle", 1.0, 0.75, 0.7, 0.8, 0.6, 0.5),
        ("old_woman", 0.0, 1.0, 0.0, 0.5, 0.3, 0.5),
        ("old_man", 1.0, 1.0, 0.2, 0.7, 0.5, 0.5),
        ("old_man_thin", 1.0, 0.95, 0.0, 0.0, 0.65, 0.5),
    ]
    return [Subject(*row) for row in rows]


SUBJECTS: tuple[Subject, ...] = tuple(_subject_grid())


def subject_named(name: str) -> Subject:
    """One of :data:`SUBJECTS` by name."""
    for subject in SUBJECTS:
        if subject.name == name:
            return subject
    raise KeyError(f"unknown subject {name!r}; choose one of {', '.join(s.name for s in SUBJECTS)}")
