"""``python -m ib_addon``: the command-line contract.

Exit status 0 on success, 2 on bad input (one line on stderr, no output
file written), 1 on an unexpected failure.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import io
from .cli_arguments import (
    build_parser,
    settings_from,
    skin_options_from,
    surface_options_from,
)
from .errors import InputError


def check_output_paths(*paths) -> None:
    """Fail before any work when an output cannot be written as asked (:func:`ib_addon.io.check_output_path`),
    or two outputs name the same file."""
    given = [Path(path) for path in paths if path is not None]
    for path in given:
        io.check_output_path(path)
    resolved = [path.resolve() for path in given]
    if len(set(resolved)) < len(resolved):
        raise InputError("two outputs name the same file")


class ProgressBar:
    """``progress(stage, fraction)`` drawn as one self-overwriting line on a stream."""

    WIDTH = 30

    def __init__(self, stream):
        self.stream = stream
        self.last = None

    #: The bar drawn last and not yet ended by a newline, if any (:func:`end_progress_line`).
    unfinished: "ProgressBar | None" = None

    def __call__(self, stage: str, fraction: float) -> None:
        fraction = min(max(float(fraction), 0.0), 1.0)
        filled = int(round(fraction * self.WIDTH))
        line = f"\r[{'#' * filled}{'-' * (self.WIDTH - filled)}] {100 * fraction:3.0f}% {stage:<14}"
        if line != self.last:
            ProgressBar.unfinished = self  # before the write: Ctrl-C may come as soon as the line is out
            self.stream.write(line)
            self.stream.flush()
            self.last = line
        if stage == "done":
            self.stream.write("\n")
            self.stream.flush()
            ProgressBar.unfinished = None


def end_progress_line() -> None:
    """End a progress bar cut short (an error, Ctrl-C), so the message that follows is a line of its own."""
    bar, ProgressBar.unfinished = ProgressBar.unfinished, None
    if bar is not None:
        bar.stream.write("\n")
        bar.stream.flush()


def progress_callback(args):
    """A progress bar on stderr when it is a terminal or ``--progress`` is given, else None."""
    if args.progress or sys.stderr.isatty():
        return ProgressBar(sys.stderr)
    return None


def prepare_spectra(shapes_and_k, args, progress) -> None:
    """Compute (or load from the cache) each shape's spectrum, reporting the eigensolves' progress."""
    from .cache import cached_spectrum, check_cache_folder

    check_cache_folder(args.cache_dir)
    count = len(shapes_and_k)
    for i, (shape, k) in enumerate(shapes_and_k):
        report = None
        if progress is not None:
            report = lambda fraction, i=i: progress("eigensolve", 0.5 * (i + fraction) / count)
            report(0.0)
        cached_spectrum(shape, k, args.cache_dir, progress=report)


def later_stages(progress):
    """The job's own stage reports, drawn on the second half of the bar."""
    if progress is None:
        return None
    return lambda stage, fraction: progress(stage, 0.5 + 0.5 * fraction if stage != "done" else 1.0)


def run_approximate(args) -> None:
    from .shape import Shape
    from .transfer import approximate_groups

    settings = settings_from(args)
    check_output_paths(args.out, args.report)
    shape = Shape.from_file(args.mesh)
    groups = io.load_groups(args.groups)
    progress = progress_callback(args)
    if settings.k < shape.vertex_count:
        prepare_spectra([(shape, settings.k)], args, progress)
    result = approximate_groups(shape, groups, settings, progress=later_stages(progress))
    result.report.update({"mesh": args.mesh})
    for warning in result.report["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    io.save_groups(args.out, result.as_dict())
    if args.report:
        io.save_json(args.report, result.report)


def load_landmarks_for(args, source, target):
    """The ``--landmarks`` pairs, checked against both meshes (None without the option)."""
    from .correspondence.landmarks import load_landmarks

    if not args.landmarks:
        return None
    if args.map in ("identity", "p2p"):
        raise InputError(f"--landmarks does not apply to --map {args.map}")
    return load_landmarks(args.landmarks, source.input_vertex_count, target.input_vertex_count)


def intrinsic_options_from(args):
    """The intrinsic estimate's options the command line asked for (checked when built)."""
    from .correspondence import IntrinsicOptions

    return IntrinsicOptions(automatic_landmarks=args.auto_landmarks, both_directions=args.both_directions, proxy=args.proxy,
                            polish_size=args.polish_size, extrinsic_refinement=args.extrinsic_refinement)


def estimate_for(args, source, target, k_source: int, k_target: int):
    """The map estimate the command line asked for."""
    from .correspondence import MapOptions, map_for

    landmarks = load_landmarks_for(args, source, target)
    p2p = io.load_p2p(args.p2p) if getattr(args, "p2p", None) else None
    if p2p is not None and args.map != "p2p":
        raise InputError("--p2p needs --map p2p")
    intrinsic = intrinsic_options_from(args)
    surface = surface_options_from(args) if hasattr(args, "surface_distance") else None
    options = MapOptions(
        args.map, landmarks=landmarks, p2p=p2p, align=args.align, refine=args.refine, intrinsic=intrinsic, surface=surface,
        swap_sides=getattr(args, "swap_sides", False),
    )
    return map_for(source, target, k_source, k_target, options)


def run_transfer(args) -> None:
    from .stage_seconds import StageSeconds

    clock = StageSeconds(from_process_start=True)  # the interpreter's start and imports are the stage "start"
    with clock.stage("load"):
        from .blas_threads import blas_threads_for
        from .shape import Shape
        from .transfer import check_k, pulls_back_through_known_map, transfer_groups

        settings = settings_from(args)
        check_output_paths(args.out, args.report, args.p2p_out)
        source = Shape.from_file(args.source)
        target = Shape.from_file(args.target)
        groups = io.load_groups(args.groups)
        skin = skin_options_from(args)
        surface_options_from(args)  # checked before any work
        intrinsic_options_from(args)
    progress = progress_callback(args)
    with blas_threads_for(source.vertex_count, target.vertex_count):  # the CLI's stages outside transfer_groups
        if takes_surface_transfer(args, source, target):  # no spectra needed
            with clock.stage("map"):
                estimate = estimate_for(args, source, target, settings.k, settings.target_k)
        else:
            check_k(source, settings.k, "source")
            check_k(target, settings.target_k, "target")
            with clock.stage("spectrum"):
                spectra = [(source, source_spectrum_size(args, source, target, settings.k))]
                if not pulls_back_through_known_map(source, target, settings, args.map):
                    spectra.append((target, settings.target_k))
                prepare_spectra(spectra, args, progress)
            with clock.stage("map"):
                estimate = estimate_for(args, source, target, settings.k, settings.target_k)
        result = transfer_groups(
            source, target, groups, settings, map_estimate=estimate, progress=later_stages(progress), skin=skin
        )
    if result.report.get("choice", {}).get("by") == "auto":
        print(f"map: {result.report['choice']['mode']}: {result.report['choice']['reason']}", file=sys.stderr)
    result.report.update({"source": args.source, "target": args.target})
    for warning in result.report["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    with clock.stage("write"):
        io.save_groups(args.out, result.as_dict())
        if args.p2p_out:
            io.save_array(args.p2p_out, point_map_of(estimate, source, target))
    if args.report:
        result.report["seconds"] = clock.merged(result.report["seconds"])
        io.save_json(args.report, result.report)


def source_spectrum_size(args, source, target, k: int) -> int:
    """Eigenpairs to compute on the source: ``k``, or more when an intrinsic map will read more (the extrinsic
    refinement's deformation basis, :func:`~ib_addon.correspondence.extrinsic_refinement.refinement_spectrum_size`),
    so that one eigensolve serves both. Asked after :func:`takes_surface_transfer`: ``auto`` goes intrinsic
    unless the meshes share their topology or overlap (or lie apart so that their placement overlaps, rare
    between bodies, where the larger spectrum goes unused)."""
    if args.map not in ("auto", "intrinsic") or source.pieces.count != 1:
        return k
    from .correspondence.extrinsic_refinement import refinement_spectrum_size

    if args.map == "auto" and auto_copies_or_overlaps(source, target):
        return k
    return max(k, refinement_spectrum_size(source, target, intrinsic_options_from(args)))


def auto_copies_or_overlaps(source, target) -> bool:
    """``auto``'s first tests, before any shape-based map: the meshes share their topology, or their surfaces
    overlap (:func:`~ib_addon.correspondence.surfaces_overlap`, measured once per pair and kept)."""
    from .correspondence import same_topology, surfaces_overlap

    return same_topology(source, target) or surfaces_overlap(source, target)[0]


def takes_surface_transfer(args, source, target) -> bool:
    """``--map surface``, or auto's choice of it (:func:`ib_addon.correspondence.surface.around_choice`, after the
    identity and overlap tests that come first)."""
    if args.map == "surface":
        return True
    if args.map != "auto":
        return False
    from .correspondence.surface import around_choice

    if auto_copies_or_overlaps(source, target):
        return False
    return around_choice(source, target, surface_options_from(args))[0] is not None


def point_map_of(estimate, source, target):
    """The estimate's point map over input vertices (the identity and p2p modes carry theirs too)."""
    import numpy as np

    if estimate.p2p is None:
        return np.arange(target.input_vertex_count)
    return np.asarray(estimate.p2p, dtype=np.int64)


def run_match(args) -> None:
    import time

    from .correspondence import map_warning
    from .shape import Shape
    from .transfer import check_k, choice_doubt, choice_record

    check_output_paths(args.out, args.report)
    if args.k < 2:
        raise InputError(f"k must be an integer of at least 2, got {args.k}")
    intrinsic_options_from(args)  # checked before any work
    source = Shape.from_file(args.source)
    target = Shape.from_file(args.target)
    check_k(source, args.k, "source")
    check_k(target, args.k, "target")
    start = time.perf_counter()
    estimate = estimate_for(args, source, target, args.k, args.k)
    warnings = [w for w in (map_warning(estimate, source, target), choice_doubt(estimate)) if w]
    for warning in warnings:
        print(f"warning: {warning}", file=sys.stderr)
    io.save_array(args.out, point_map_of(estimate, source, target))
    if args.report:
        io.save_json(args.report, {
            "command": "match", "source": args.source, "target": args.target, "k": args.k,
            "map": {"mode": estimate.mode, **estimate.quality.as_dict()}, "choice": choice_record(estimate),
            "warnings": warnings, "seconds": round(time.perf_counter() - start, 3),
        })


def run_bench(args) -> int:
    """``bench NAME [args]``: import ``bench.NAME`` (the repository's ``bench/`` folder) and call its ``main(args)``.

    The benchmarks are not part of the package: they run from a checkout,
    where ``python -m bench NAME`` does the same.
    """
    import importlib

    if not args.name.isidentifier():
        raise InputError(f"unknown benchmark {args.name!r}")
    try:
        module = importlib.import_module(f"bench.{args.name}")
    except ModuleNotFoundError as exc:
        if exc.name == "bench":
            raise InputError(
                "the benchmarks live in the repository's bench/ folder: run this from a checkout of the repository"
            ) from None
        if exc.name == f"bench.{args.name}":
            raise InputError(f"unknown benchmark {args.name!r}") from None
        raise
    if not callable(getattr(module, "main", None)):
        raise InputError(f"benchmark {args.name!r} has no main(argv)")
    status = module.main(list(args.args))
    return status if isinstance(status, int) else 0


COMMANDS = {"approximate": run_approximate, "transfer": run_transfer, "match": run_match, "bench": run_bench}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
        status = COMMANDS[args.command](args)
        if isinstance(status, int) and status:
            return status
    except InputError as exc:
        end_progress_line()
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        end_progress_line()
        print("error: interrupted", file=sys.stderr)
        return 130
    except ModuleNotFoundError as exc:  # run outside the environment the project was installed in
        end_progress_line()
        print(
            f"error: the Python module {exc.name!r} is missing from {sys.executable}; "
            "install the project into it (`pip install -e .`, or `make setup` and `.venv/bin/python`)",
            file=sys.stderr,
        )
        return 2
    except Exception as exc:  # a bug: still one line, and a distinct status
        end_progress_line()
        print(f"internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    return 0
