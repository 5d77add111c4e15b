"""The whole job: approximate groups on a shape, or move them to another (eq. 13)."""

from __future__ import annotations

import functools
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np
import scipy.sparse as sp

from .blas_threads import sized_blas_threads
from .correspondence import (
    MapEstimate,
    MapOptions,
    MapQuality,
    active_p2p,
    estimate_map,
    map_for,
    map_warning,
    same_topology,
)
from .errors import InputError
from .indicator_basis import IndicatorBasis
from .maps import p2p_from_functional_map
from .mesh import median_edge_length
from .metrics import relative_error
from .output_rules import combine, map_trust, pull_back_matrix
from .settings import Settings
from .shape import Shape
from .spectrum import check_k as spectrum_check_k
from .skin_weights import SkinOptions, finish_skin_weights, is_partition_of_unity
from .surface_transfer import SurfaceOptions, surface_weights
from .correspondence import side_report, swapped_estimate

#: ``progress(stage, fraction)`` with fraction in [0, 1] over the whole job.
ProgressCallback = Callable[[str, float], None]


@dataclass
class GroupResult:
    """Output groups (per output-mesh vertex, in [0, 1]) and a report of the run."""

    names: list[str]
    weights: np.ndarray
    report: dict = field(default_factory=dict)
    #: The figures of the map a transfer went through (the report holds them as JSON too).
    map_quality: MapQuality | None = None
    #: Per output-mesh vertex, the trust in [0, 1] in the point map (:func:`output_rules.map_trust`),
    #: where the output rule reads the map; for the surface transfer 1 where a closest point was
    #: accepted and 0 where the weights were inpainted; None where no map is read (the ``ib`` rule).
    trust: np.ndarray | None = None

    def as_dict(self) -> dict[str, np.ndarray]:
        return {name: self.weights[:, j] for j, name in enumerate(self.names)}


class StageClock:
    """Seconds per stage, and progress reports as stages start."""

    def __init__(self, stages: list[str], progress: ProgressCallback | None):
        self.stages = stages
        self.progress = progress
        self.seconds: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str):
        if self.progress is not None:
            self.progress(name, self.stages.index(name) / len(self.stages))
        start = time.perf_counter()
        yield
        self.seconds[name] = round(time.perf_counter() - start, 4)

    def done(self):
        if self.progress is not None:
            self.progress("done", 1.0)


def empty_groups_warning(
    names: list[str], values: np.ndarray, weights: np.ndarray, where: str, small_pieces: np.ndarray | None = None
) -> str | None:
    """A warning naming the groups with weight somewhere in ``values`` and none in ``weights`` (clipped output), else None.

    ``values`` should hold the surface's (active) vertices only: weight on a
    loose vertex is never kept (it has no area), so losing it is no news.
    Groups whose weight lies only on ``small_pieces`` (active vertices of
    the source's small pieces, :meth:`Spectrum.left_out`) are named apart:
    the target has no piece their pieces were matched to.
    """
    empty = [j for j in range(len(names)) if np.any(values[:, j] > 0) and not np.any(weights[:, j] > 0)]
    if not empty:
        return None
    elsewhere = np.ones(values.shape[0], dtype=bool)
    if small_pieces is not None:
        elsewhere[small_pieces] = False
    on_pieces = [j for j in empty if not np.any(values[elsewhere, j] > 0)]
    messages = []
    for chosen, reason in (
        ([j for j in empty if j not in on_pieces], "too small for the basis: raise the sample ratio or max samples, or lower rho"),
        (on_pieces, "their weight lies on small separate pieces of the source that no piece of the target was matched to"),
    ):
        if chosen:
            shown = ", ".join(repr(names[j]) for j in chosen[:5]) + (f" and {len(chosen) - 5} more" if len(chosen) > 5 else "")
            messages.append(f"{len(chosen)} group(s) came out empty {where}: {shown} ({reason})")
    return "; ".join(messages)


def group_matrix(groups: Mapping[str, np.ndarray], vertex_count: int) -> tuple[list[str], np.ndarray]:
    """Validate named groups (one weight per vertex, finite) and stack them as columns."""
    if not groups:
        raise InputError("no vertex groups were given")
    names = list(groups)
    columns = []
    for name in names:
        values = np.asarray(groups[name], dtype=np.float64).reshape(-1)
        if values.shape[0] != vertex_count:
            raise InputError(
                f"group {name!r} has {values.shape[0]} weights, the mesh has {vertex_count} vertices"
            )
        if not np.all(np.isfinite(values)):
            raise InputError(f"group {name!r} has non-finite weights")
        columns.append(values)
    return names, np.stack(columns, axis=1)


def basis_key(shape: Shape, k: int, settings: Settings) -> tuple:
    """Every parameter of a shape's basis, and the number of eigenpairs computed so far (a later, larger solve gives a new basis)."""
    return (k, tuple(settings.taus), settings.gamma, settings.sample_ratio, settings.seed, settings.max_samples, shape.spectrum_k)


def kept_basis(shape: Shape, k: int, settings: Settings) -> IndicatorBasis | None:
    """The basis :func:`shape_basis` keeps with the shape (:attr:`Shape.kept_basis`), if it was built for these settings."""
    kept = shape.kept_basis
    return kept[1] if kept is not None and kept[0] == basis_key(shape, k, settings) else None


def shape_basis(shape: Shape, k: int, settings: Settings) -> IndicatorBasis:
    """The shape's indicator basis (Alg. 1) for these settings, kept with the shape.

    One basis is kept per shape, the last one built, so a script that
    sends groups from one source to many targets builds the source's basis
    once, and trying other settings does not pile up bases.
    :meth:`Shape.set_spectrum` drops it.
    """
    shape.spectrum(k)
    basis = kept_basis(shape, k, settings)
    if basis is None:
        basis = IndicatorBasis.build(
            shape, k, settings.taus, settings.gamma, settings.sample_ratio, settings.seed, max_samples=settings.max_samples,
        )
        shape.kept_basis = (basis_key(shape, k, settings), basis)
    return basis


def encode(basis: IndicatorBasis, values: np.ndarray, settings: Settings) -> np.ndarray:
    """Coefficients by the configured rule (eq. 8 or eq. 9)."""
    return basis.encode(values, method=settings.coefficients, rho=settings.rho)


def approximate_groups(
    shape: Shape, groups: Mapping[str, np.ndarray], settings: Settings = Settings(), progress: ProgressCallback | None = None
) -> GroupResult:
    """Encode each group in the shape's indicator basis and decode it again (eq. 8/9).

    The report holds each group's approximation error (eq. 14, on the
    unclipped reconstruction); the returned weights are clipped to [0, 1].
    """
    names, values = group_matrix(groups, shape.input_vertex_count)
    check_k(shape, settings.k, "mesh")
    clock = StageClock(["spectrum", "basis", "coefficients"], progress)
    with clock.stage("spectrum"):
        shape.spectrum(settings.k)
    with clock.stage("basis"):
        basis = shape_basis(shape, settings.k, settings)
    with clock.stage("coefficients"):
        alpha = encode(basis, values, settings)
        raw = basis.decode(alpha)
    clock.done()
    errors = relative_error(values, raw, shape.input_mass)
    report = {
        "command": "approximate",
        "parameters": settings.as_dict(),
        "vertices": shape.input_vertex_count,
        "basis_size": basis.size,
        "samples": int(basis.samples.size),
        "piece_atoms": basis.piece_atoms,
        "seconds": clock.seconds,
        "groups": {
            name: {"approximation_error": float(errors[j]), "atoms": int(np.count_nonzero(alpha[:, j]))}
            for j, name in enumerate(names)
        },
    }
    weights = np.clip(raw, 0.0, 1.0)
    report["warnings"] = [w for w in [empty_groups_warning(names, shape.from_input(values), weights, "in the approximation")] if w]
    return GroupResult(names, weights, report)


def check_k(shape: Shape, k: int, label: str) -> None:
    """k must be below the number of (active) vertices (:func:`spectrum.check_k`)."""
    spectrum_check_k(shape.vertex_count, k, label)


def pull_back_and_trust(
    source: Shape, target: Shape, values: np.ndarray, estimate: MapEstimate, point_map: Callable[[], np.ndarray]
):
    """``Π f`` per active target vertex and the trust ``w`` in Π (:func:`output_rules.map_trust`).

    Π is the estimate's own pull-back (a spatial map's barycentric one), else
    the one-hot matrix of ``point_map()`` (:func:`active_point_map`). The
    identity map is trusted everywhere: it is right by construction.
    """
    pull_back = estimate.pull_back
    if pull_back is None:
        pull_back = pull_back_matrix(point_map(), source.vertex_count)
    pulled = pull_back @ source.from_input(values)
    if estimate.mode == "identity":
        return pulled, np.ones(target.vertex_count)
    source_length = median_edge_length(source.mesh.vertices, source.edges)
    trust = map_trust(source.mesh.vertices, target.mesh.vertices, target.edges, source_length, pull_back)
    return pulled, trust


def active_point_map(source: Shape, target: Shape, estimate: MapEstimate, k_source: int, k_target: int) -> np.ndarray:
    """The estimate's point map over active vertices (each target vertex's source vertex).

    Its own point map when it has one (already over active vertices), else
    its p2p over input vertices (a given estimate's, checked here), else the
    source vertex of the largest weight in each row of its pull-back, else
    the point map read from C (:func:`maps.p2p_from_functional_map`).
    """
    if estimate.point_map is not None:
        return estimate.point_map
    if estimate.p2p is not None:
        return active_p2p(source, target, estimate.p2p)
    if estimate.pull_back is not None:
        return np.asarray(sp.csr_matrix(estimate.pull_back).argmax(axis=1)).ravel()
    return p2p_from_functional_map(
        estimate.functional_map, source.spectrum(k_source).eigenvectors, target.spectrum(k_target).eigenvectors
    )


def pulls_back_through_known_map(source: Shape, target: Shape, settings: Settings, map_mode: str) -> bool:
    """Whether a transfer never needs the target's spectrum: its groups are pulled back through a known point map.

    True for the identity (``identity``, or ``auto`` on the same topology)
    with the ``pointmap`` or ``hybrid`` rule (the identity is trusted
    everywhere, so the hybrid output is its pull-back alone), and for a
    given point map (``p2p``) with the ``pointmap`` rule. Then neither the
    target's spectrum, nor C, nor the transferred basis is built.
    """
    if settings.output_rule == "ib":
        return False
    if map_mode == "identity" or (map_mode == "auto" and same_topology(source, target)):
        return True
    return map_mode == "p2p" and settings.output_rule == "pointmap"


def needs_spectra(map_mode: str) -> bool:
    """Whether the spectra are computed before the map: not for the surface transfer, which needs none,
    nor for ``auto``, whose map computes the ones its choice needs."""
    return map_mode not in ("surface", "auto")


@sized_blas_threads
def transfer_groups(
    source: Shape,
    target: Shape,
    groups: Mapping[str, np.ndarray],
    settings: Settings = Settings(),
    map_mode: str = "identity",
    p2p: np.ndarray | None = None,
    progress: ProgressCallback | None = None,
    map_estimate: MapEstimate | None = None,
    map_options: MapOptions | None = None,
    skin: SkinOptions = SkinOptions(),
    surface: SurfaceOptions | None = None,
    locked: np.ndarray | None = None,
    swap_sides: bool = False,
    **map_arguments,
) -> GroupResult:
    """Move groups from ``source`` to ``target`` through the indicator basis.

    Steps: spectra of both shapes (k_M, k_N); the functional map C by
    ``map_mode`` and ``map_arguments`` (:func:`~ib_addon.correspondence.estimate_map`), or
    as one :class:`~ib_addon.correspondence.MapOptions` record (``map_options``, whose mode then
    wins), or a given ``map_estimate``; the basis on the source
    (Alg. 1) and its coefficients (eq. 8/9); the basis on the target through
    C (eq. 11–12); the target groups ``g = I^N α`` (eq. 13), combined with
    the point map's pull-back by ``settings.output_rule``
    (:mod:`output_rules`; ``"ib"`` is eq. 13 alone), clipped to [0, 1].
    Where the rule takes the pull-back alone (``pointmap``, or ``hybrid``
    where every vertex trusts the map, as through the identity) the
    target's basis is not built, and with a map known as a point map
    neither its spectrum nor C (:func:`pulls_back_through_known_map`).
    The report's approximation errors (eq. 14) still come from the source's
    basis.

    A map of mode ``surface`` (a target lying around part of the source,
    ``map_mode="surface"`` or auto's choice; ``surface``: its
    :class:`~ib_addon.surface_transfer.SurfaceOptions`) makes the weights
    itself (:func:`surface_transfer.surface_weights`): neither spectra nor
    a basis are built. Every rule's output is then finished as skin weights
    by ``skin`` (:func:`skin_weights.finish_skin_weights`): groups forming
    a partition of unity on the source keep it on the target; ``locked``
    (a bool per group) marks groups that normalizing leaves as they are.
    ``swap_sides`` swaps left and right where the meshes' placement doubts
    an intrinsic map's sides (:func:`correspondence.side_warnings.swapped_estimate`).
    """
    names, values = group_matrix(groups, source.input_vertex_count)
    if map_options is not None:
        map_mode = map_options.mode
    k_source, k_target = settings.k, settings.target_k
    # the surface transfer needs no spectra: auto checks k once its choice is known
    if map_estimate is not None and map_estimate.mode != "surface" or map_estimate is None and map_mode != "surface":
        check_k(source, k_source, "source")
        if map_estimate is not None or map_mode != "auto":
            check_k(target, k_target, "target")
    clock = StageClock(["spectrum", "map", "basis", "coefficients", "transfer"], progress)
    with clock.stage("spectrum"):
        if map_estimate is None and needs_spectra(map_mode):
            source.spectrum(k_source)
            # a given estimate's C reads the target's spectrum itself, when it is needed at all
            if not pulls_back_through_known_map(source, target, settings, map_mode):
                target.spectrum(k_target)
    with clock.stage("map"):
        if map_estimate is None and map_options is not None:
            map_estimate = map_for(source, target, k_source, k_target, map_options)
        elif map_estimate is None:
            map_estimate = estimate_map(
                source, target, k_source, k_target, map_mode, p2p=p2p, surface=surface, swap_sides=swap_sides,
                **map_arguments,
            )
        elif swap_sides:  # a given estimate, with left and right swapped where the placement doubts them
            map_estimate = swapped_estimate(source, target, map_estimate, k_source, k_target)
    source_partition = is_partition_of_unity(source.from_input(values))
    if map_estimate.mode != "surface":
        check_k(target, k_target, "target")
    if map_estimate.mode == "surface":
        return surface_result(source, target, names, values, map_estimate, settings, skin, locked, source_partition, clock)
    with clock.stage("basis"):
        source.spectrum(k_source)
        basis = shape_basis(source, k_source, settings)
    with clock.stage("coefficients"):
        alpha = encode(basis, values, settings)
        source_errors = relative_error(values, basis.decode(alpha), source.input_mass)
    with clock.stage("transfer"):
        point_map = functools.cache(lambda: active_point_map(source, target, map_estimate, k_source, k_target))
        pulled = trust = None
        if settings.output_rule != "ib":
            pulled, trust = pull_back_and_trust(source, target, values, map_estimate, point_map)
        basis_values = None  # not needed where the rule takes the pull-back alone
        if settings.output_rule == "ib" or (settings.output_rule == "hybrid" and np.any(trust < 1.0)):
            used = np.flatnonzero(np.any(alpha != 0, axis=1))  # only these Gaussians are needed on the target
            # small pieces' atoms, and atoms on the target's small pieces, follow the point map
            follow = point_map() if basis.piece_atoms or target.spectrum(k_target).left_out().size else None
            target_basis = basis.transfer(target, map_estimate.functional_map, columns=used, point_map=follow)
            basis_values = target_basis.matrix @ alpha  # eq. 13, per active target vertex
        combined = combine(settings.output_rule, basis_values, pulled, trust)
        finished, skin_figures = finish_skin_weights(combined, skin, source_partition, locked, fallback=pulled)
        raw = target.to_input(finished)
    clock.done()
    report = {
        **report_head(source, target, settings, map_estimate, basis.size, int(basis.samples.size), basis.piece_atoms),
        "output_rule": settings.output_rule,
        "skin": skin_figures,
        "seconds": clock.seconds,
        "groups": {
            name: {"approximation_error": float(source_errors[j]), "atoms": int(np.count_nonzero(alpha[:, j]))}
            for j, name in enumerate(names)
        },
    }
    if trust is not None:
        report["trusted_share"] = round(float(target.mass @ trust / target.mass.sum()), 4)
    weights = np.clip(raw, 0.0, 1.0)
    # left and right against the meshes' placement (ib_addon.symmetry)
    sides, side_note = side_report(source, target, map_estimate, names, weights)
    if sides is not None:
        report["sides"] = sides
    report["warnings"] = [
        w for w in [map_warning(map_estimate, source, target), choice_doubt(map_estimate), side_note, empty_groups_warning(
            names, source.from_input(values), weights, "on the target", source.spectrum(k_source).left_out()
        )] if w
    ]
    return GroupResult(names, weights, report, map_estimate.quality,
                       trust=None if trust is None else target.to_input(trust))


def report_head(source: Shape, target: Shape, settings: Settings, estimate: MapEstimate, basis_size: int,
                samples: int, piece_atoms: int) -> dict:
    """What every transfer report opens with: the command, its parameters, the meshes' sizes, the basis, and the
    map with its figures and the reason it was chosen."""
    return {
        "command": "transfer",
        "parameters": settings.as_dict(),
        "source_vertices": source.input_vertex_count,
        "target_vertices": target.input_vertex_count,
        "basis_size": basis_size,
        "samples": samples,
        "piece_atoms": piece_atoms,
        "map": {"mode": estimate.mode, **estimate.quality.as_dict()},
        "choice": choice_record(estimate),
    }


def choice_doubt(estimate: MapEstimate) -> str:
    """Auto's doubt about its own choice (:attr:`~ib_addon.map_choice.MapChoice.doubt`), or ""."""
    return estimate.choice.doubt if estimate.choice is not None else ""


def choice_record(estimate: MapEstimate) -> dict:
    """The map that ran and why: auto's :class:`~ib_addon.map_choice.MapChoice`, or the mode asked for."""
    if estimate.choice is not None:
        return {"mode": estimate.choice.mode, "reason": estimate.choice.reason, "by": "auto"}
    return {"mode": estimate.mode, "reason": "asked for", "by": "user"}


def surface_result(source: Shape, target: Shape, names: list[str], values: np.ndarray, estimate: MapEstimate,
                   settings: Settings, skin: SkinOptions, locked, source_partition: bool, clock: StageClock) -> GroupResult:
    """The job through the surface transfer (:func:`surface_transfer.surface_weights`): no spectra, no basis."""
    with clock.stage("transfer"):
        active_values = source.from_input(values)
        result = surface_weights(source, target, active_values, estimate.surface)
        finished, skin_figures = finish_skin_weights(result.weights, skin, source_partition, locked, fallback=result.pulled)
        weights = np.clip(target.to_input(finished), 0.0, 1.0)
    clock.done()
    report = {
        **report_head(source, target, settings, estimate, 0, 0, 0),
        "output_rule": "surface",
        "surface": {**result.figures, "smoothing": estimate.surface.options.smoothing,
                    "flipped_normals": estimate.surface.options.flipped_normals},
        "skin": skin_figures,
        "seconds": clock.seconds,
        "groups": {name: {} for name in names},
    }
    # the trust of the surface transfer: the share of the target's area whose closest point was accepted
    report["trusted_share"] = result.figures["accepted_share"]
    # groups far from a target lying around part of the source come out empty by design: no warning for them
    report["warnings"] = []
    return GroupResult(names, weights, report, estimate.quality,
                       trust=target.to_input(result.accepted.astype(float)))
