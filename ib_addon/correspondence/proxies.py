"""Coarse stand-ins for large meshes: the map estimated between proxies, lifted and refined on the full shapes."""

from __future__ import annotations

import weakref
from dataclasses import replace

import numpy as np

from ..proxy import lift_point_map, proxy_mesh
from ..shape import Shape
from ..zoomout import fit_map
from .estimate import MapQuality, ProgressCallback, ProxyFigures
from .options import PROXY_KEEP_FACTOR, IntrinsicOptions
from .quality import map_quality
from .refinement import landmark_features, zoomed_point_map, zoomout_rows


#: :func:`shape_proxy` kept per shape and proxy size, for as long as the shape lives.
_PROXIES: "weakref.WeakKeyDictionary[Shape, dict]" = weakref.WeakKeyDictionary()


def uses_proxy(options: IntrinsicOptions, source: Shape, target: Shape) -> bool:
    """Whether :func:`proxy_map` runs: ``options.proxy`` is ``"on"``, or ``"auto"`` and a proxy coarsens the larger
    piece (more than :attr:`IntrinsicOptions.proxy_above_vertices`, 30K by default); never when neither piece has more vertices than a proxy would."""
    larger = max(source.vertex_count, target.vertex_count)
    if larger <= options.proxy_vertices:
        return False
    return options.proxy == "on" or (options.proxy == "auto" and larger > options.proxy_above_vertices)


def shape_proxy(shape: Shape, count: int, keep_factor: int = PROXY_KEEP_FACTOR) -> tuple[Shape, np.ndarray, np.ndarray]:
    """The shape's proxy (:func:`proxy.proxy_mesh`, in the shape's unit-area coordinates) as a Shape, each
    vertex's proxy vertex and the proxy's vertices; kept with the shape, so a source mapped onto several
    targets builds its proxy (and the proxy's spectrum) once. A shape of at most ``keep_factor · count``
    vertices is its own proxy (a 13K mesh mapped onto a 200K one is not coarsened): a copy over its active
    vertices, so that the proxy's input vertices are the shape's active ones, with the spectrum it has."""

    kept = _PROXIES.setdefault(shape, {})
    if (count, keep_factor) in kept:
        return kept[count, keep_factor]

    def build():
        if shape.vertex_count <= keep_factor * count:
            copy = Shape(shape.mesh.vertices, shape.mesh.faces, weld=False)
            if shape.spectrum_k and copy.vertex_count == shape.vertex_count:
                copy.set_spectrum(shape.spectrum(shape.spectrum_k))
            return copy, np.arange(shape.vertex_count), shape.mesh.vertices
        vertices, faces, cluster = proxy_mesh(shape.mesh.vertices, shape.mesh.faces, shape.graph, count)
        return Shape(vertices, faces, weld=False), cluster, vertices

    kept[count, keep_factor] = build()
    return kept[count, keep_factor]


def proxy_landmarks(landmarks: np.ndarray, source_cluster: np.ndarray, target_cluster: np.ndarray) -> np.ndarray:
    """Landmark pairs (active vertices) as pairs of proxy vertices; of pairs sharing a target proxy vertex the first is kept."""
    if landmarks.size == 0:
        return landmarks
    pairs = np.stack([source_cluster[landmarks[:, 0]], target_cluster[landmarks[:, 1]]], axis=1)
    _, first = np.unique(pairs[:, 1], return_index=True)
    return pairs[np.sort(first)]


def proxy_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions,
    progress: ProgressCallback | None = None,
) -> tuple[np.ndarray, MapQuality]:
    """Point map over active vertices of two connected shapes, estimated on proxies and refined on the shapes.

    1. Both shapes are cut into about ``options.proxy_vertices`` cells along
       the surface (:func:`shape_proxy`, :func:`proxy.proxy_mesh`); the
       proxies get their own spectra (k = size).
    2. :func:`intrinsic_map` runs between the proxies, with the automatic
       landmarks and both directions as ``options`` sets them for that size,
       and the landmarks carried to the proxies (:func:`proxy_landmarks`).
    3. Each target vertex takes its cell's match
       (:func:`proxy.lift_point_map`); given landmarks are fixed.
    4. That point map's C at ``options.selection_size`` (:func:`~ib_addon.zoomout.fit_map`
       on ZoomOut's samples) goes on as a candidate of the estimate on the
       shapes would: ZoomOut to ``size`` on the full shapes' spectra, the
       point map of every vertex and the refinement rounds
       (:func:`zoomed_point_map`).

    On the stretched 214K pair of ``bench speed`` one estimate at full
    resolution swapped parts of the hands (14 % of the vertices more than
    5 % of the diagonal off), the proxies none (docs/correspondence.md).
    Refining the lifted map directly, without step 4's ZoomOut, left it
    coarser in the hands (mean error 0.0136 of the diagonal there, 0.0055
    with it).
    The figures of the proxies' estimate are under ``quality.proxy``.
    """
    from .intrinsic import intrinsic_map  # the estimate between the proxies is the whole intrinsic map

    source_proxy, source_cluster, source_proxy_vertices = shape_proxy(source, options.proxy_vertices, options.proxy_keep_factor)
    target_proxy, target_cluster, target_proxy_vertices = shape_proxy(target, options.proxy_vertices, options.proxy_keep_factor)
    proxy_size = min(size, source_proxy.vertex_count - 1, target_proxy.vertex_count - 1)
    inner = None if progress is None else (lambda stage, f: progress(f"{stage} (proxy)", 0.8 * f))
    estimate = intrinsic_map(
        source_proxy, target_proxy, proxy_size, proxy_size, proxy_landmarks(landmarks, source_cluster, target_cluster),
        replace(options, proxy="off", pull_back_in_triangles=False), inner,
    )
    lifted = lift_point_map(estimate.point_map, target_cluster, target_proxy_vertices, source.mesh.vertices, source_proxy_vertices)
    if landmarks.size:
        lifted[landmarks[:, 1]] = landmarks[:, 0]
    if progress:
        progress("zoomout", 0.82)
    samples = zoomout_rows(source, target, landmarks, options)
    rows, weights = samples[0], samples[1]
    start = min(options.selection_size, size)
    phi_m, phi_n = source.spectrum(size).eigenvectors, target.spectrum(size).eigenvectors
    initial = fit_map(phi_n[rows, :start], weights, phi_m[lifted[rows], :start])
    features = landmark_features(source, target, size, landmarks, options.landmark_feature_weight)
    p2p, rounds = zoomed_point_map(initial, source, target, size, landmarks, options, samples, features)
    inner_quality = replace(estimate.quality, candidates=None)
    quality = MapQuality.of(
        map_quality(source, target, p2p), refine_rounds=rounds,
        automatic_landmarks=inner_quality.found_landmarks,
        proxy=ProxyFigures((source_proxy.vertex_count, target_proxy.vertex_count), inner_quality),
        direction=inner_quality.direction,  # decided on the proxies
    )
    return p2p, quality
