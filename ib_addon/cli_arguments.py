"""The command line's arguments: the parser, and the records its arguments fill.

``build_parser`` defines the ``python -m ib_addon`` commands; the ``*_from``
functions turn parsed arguments into the core's records (:class:`Settings`,
:class:`~ib_addon.surface_transfer.SurfaceOptions`,
:class:`~ib_addon.skin_weights.SkinOptions`). The commands themselves are in
:mod:`ib_addon.cli`.
"""

from __future__ import annotations

import argparse

from .errors import InputError
from .output_rules import OUTPUT_RULES
from .settings import (
    COEFFICIENT_METHODS,
    DEFAULT_GAMMA,
    DEFAULT_K,
    DEFAULT_MAX_SAMPLES,
    DEFAULT_RHO,
    DEFAULT_SAMPLE_RATIO,
    DEFAULT_TAUS,
    Settings,
)


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2."""

    def error(self, message):
        raise InputError(f"{self.prog}: {message}")


def add_settings_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("method parameters")
    group.add_argument("--k", type=int, default=DEFAULT_K, help=f"eigenpairs on the source (default {DEFAULT_K})")
    group.add_argument("--k-target", type=int, default=None, help="eigenpairs on the target (default: --k)")
    group.add_argument("--taus", type=float, nargs="+", default=list(DEFAULT_TAUS), help="spreads of the spectral Gaussians (eq. 6)")
    group.add_argument("--gamma", type=float, default=DEFAULT_GAMMA, help="binarisation threshold in (0, 1)")
    group.add_argument("--sample-ratio", type=float, default=DEFAULT_SAMPLE_RATIO, help="share of vertices used as centres, in (0, 1]")
    group.add_argument("--max-samples", type=int, default=DEFAULT_MAX_SAMPLES, help=f"at most this many centres; 0: no limit (default {DEFAULT_MAX_SAMPLES})")
    group.add_argument("--coefficients", choices=COEFFICIENT_METHODS, default="sparse", help="sparse: Batch-OMP (eq. 9); lstsq: eq. 8")
    group.add_argument("--rho", type=float, default=DEFAULT_RHO, help="price of one atom in eq. 9")
    group.add_argument("--seed", type=int, default=0, help="seed of the first farthest-point sample (an integer >= 0)")
    run = parser.add_argument_group("running")
    run.add_argument("--cache-dir", default=None, help="keep spectra in this folder and reuse them (default: $IB_ADDON_CACHE_DIR, else no cache)")
    run.add_argument("--progress", action="store_true", help="show a progress bar on stderr even when it is not a terminal")


def settings_from(args) -> Settings:
    return Settings(
        k=args.k,
        k_target=args.k_target,
        taus=tuple(args.taus),
        gamma=args.gamma,
        sample_ratio=args.sample_ratio,
        max_samples=args.max_samples,
        coefficients=args.coefficients,
        rho=args.rho,
        seed=args.seed,
        output_rule=getattr(args, "output_rule", "hybrid"),
    )


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="python -m ib_addon", description="Vertex groups through the Indicator Basis.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    approx = commands.add_parser("approximate", help="approximate groups in a mesh's own indicator basis")
    approx.add_argument("mesh")
    approx.add_argument("--groups", required=True, help="input .npz: one array per group, one weight per vertex")
    approx.add_argument("--out", required=True, help="output .npz")
    approx.add_argument("--report", help="JSON report")
    add_settings_arguments(approx)

    transfer = commands.add_parser("transfer", help="transfer groups from SOURCE to TARGET")
    transfer.add_argument("source")
    transfer.add_argument("target")
    transfer.add_argument("--groups", required=True, help="input .npz on the source")
    transfer.add_argument("--out", required=True, help="output .npz on the target")
    transfer.add_argument("--report", help="JSON report")
    add_map_arguments(transfer, with_p2p=True)
    transfer.add_argument("--p2p-out", help="write the point map used (.npy: source vertex of each target vertex)")
    transfer.add_argument(
        "--output-rule", choices=OUTPUT_RULES, default="hybrid",
        help="hybrid (default): the point map's pull-back where the map is continuous, the indicator basis where it "
             "tears; ib: the paper's eq. 13 alone; pointmap: the pull-back alone",
    )
    add_surface_arguments(transfer)
    add_skin_arguments(transfer)
    add_settings_arguments(transfer)

    match = commands.add_parser("match", help="estimate the point map from TARGET to SOURCE")
    match.add_argument("source")
    match.add_argument("target")
    match.add_argument("--out", required=True, help="output .npy: for each target vertex its source vertex (-1: loose vertex)")
    match.add_argument("--report", help="JSON report")
    add_map_arguments(match, with_p2p=False)
    match.add_argument("--k", type=int, default=DEFAULT_K, help=f"eigenpairs on each mesh (default {DEFAULT_K})")

    bench = commands.add_parser("bench", help="run a benchmark of the checkout: python -m bench NAME [args]")
    bench.add_argument("name", help="benchmark module in the repository's bench/ folder (e.g. correspondence)")
    bench.add_argument("args", nargs=argparse.REMAINDER, help="arguments of the benchmark")
    return parser


def add_surface_arguments(parser: argparse.ArgumentParser) -> None:
    from .surface_transfer import DEFAULT_ANGLE, DEFAULT_DISTANCE

    group = parser.add_argument_group("surface transfer (a target around part of the source: garments, parts, scans)")
    group.add_argument("--surface-distance", type=float, default=DEFAULT_DISTANCE,
                       help=f"accept a closest point within this share of the source's bounding-box diagonal "
                            f"(default {DEFAULT_DISTANCE})")
    group.add_argument("--surface-angle", type=float, default=DEFAULT_ANGLE,
                       help=f"… whose normal is within this many degrees of the target's (default {DEFAULT_ANGLE:g})")
    group.add_argument("--no-flipped-normals", action="store_true",
                       help="do not turn back target pieces wound the other way before the normal test")
    group.add_argument("--smoothing", type=int, default=0, help="smoothing passes over the inpainted vertices (default 0)")


def add_skin_arguments(parser: argparse.ArgumentParser) -> None:
    from .skin_weights import PARTITION_CHOICES

    group = parser.add_argument_group("skin weights")
    group.add_argument("--partition", default="auto", choices=PARTITION_CHOICES,
                       help="keep the groups' partition of unity (auto, the default: when the source's rows sum to 1)")
    group.add_argument("--normalize", action="store_true", help="make every target row sum to 1")
    group.add_argument("--limit-total", type=int, default=0, help="at most this many groups per vertex (0: no limit)")
    group.add_argument("--clean", type=float, default=0.0, help="drop weights below this (default 0)")


def surface_options_from(args):
    from .surface_transfer import SurfaceOptions

    return SurfaceOptions(distance=args.surface_distance, angle=args.surface_angle,
                          flipped_normals=not args.no_flipped_normals, smoothing=args.smoothing)


def skin_options_from(args):
    from .skin_weights import SkinOptions

    return SkinOptions(partition=args.partition, normalize=args.normalize, limit_total=args.limit_total, clean=args.clean)


def add_map_arguments(parser: argparse.ArgumentParser, with_p2p: bool) -> None:
    from .correspondence import ALIGNMENTS, IntrinsicOptions

    defaults = IntrinsicOptions()

    modes = ["auto", "identity", "spatial", "surface", "intrinsic"] + (["p2p"] if with_p2p else [])
    group = parser.add_argument_group("correspondence")
    group.add_argument("--map", default="auto", choices=modes,
                       help="auto (default): identity for the same topology, spatial when the surfaces overlap, surface "
                            "when the target lies around part of the source (garments, parts, partial scans), spatial when "
                            "they overlap in other units, moved or with another up axis, intrinsic otherwise")
    if with_p2p:
        group.add_argument("--p2p", help=".npy: for each target vertex its source vertex (with --map p2p)")
    group.add_argument("--landmarks", help="text file of 'source_index target_index' lines (corresponding vertices)")
    group.add_argument("--align", default="none", choices=ALIGNMENTS, help="ICP before the spatial map")
    group.add_argument("--refine", action="store_true", help="refine a spatial map by ZoomOut iterations at full size")
    group.add_argument("--auto-landmarks", default="auto", choices=["auto", "on", "off"],
                       help="intrinsic map without --landmarks: pair the meshes' extremities (head, hands, feet) "
                            "through a first estimate and estimate again with them as landmarks, about twice the "
                            f"time (auto, the default: up to {defaults.automatic_landmark_vertices // 1000}K vertices, "
                            "and always on the proxies)")
    group.add_argument("--both-directions", default="auto", choices=["auto", "on", "off"],
                       help="intrinsic map: also estimate it from the target to the source and use its inverse when "
                            "that keeps geodesic distances clearly better (catches swapped limbs), about twice the "
                            f"time again (auto, the default: up to {defaults.both_directions_vertices // 1000}K vertices, "
                            "and always on the proxies)")
    group.add_argument("--swap-sides", action="store_true",
                       help="intrinsic map: swap left and right where the meshes' placement says they are mirrored "
                            "(the parts a mirror warning names; the whole map when it is a mirror image)")
    group.add_argument("--proxy", default="auto", choices=["auto", "on", "off"],
                       help="intrinsic map: estimate it on coarse copies of the meshes (about 15K vertices, with the "
                            "automatic landmarks and both directions) and refine it on the full meshes "
                            f"(auto, the default: above {defaults.proxy_above_vertices // 1000}K vertices)")
    group.add_argument("--polish-size", type=int, default=defaults.polish_size, metavar="K",
                       help="intrinsic map: end with a few full-resolution rounds at K eigenfunctions when K is above "
                            "the map's size (0, the default: none); costs both meshes' K eigenpairs")
    group.add_argument("--extrinsic-refinement", default=defaults.extrinsic_refinement, choices=["off", "on", "auto"],
                       help="intrinsic map: end by deforming the source onto the target and matching again in spectral "
                            "and 3-D coordinates together, which moves part boundaries between bodies of other "
                            "proportions (auto, the default: up to 30K vertices a mesh, not for one body in two "
                            "poses; on; off)")
