"""``python -m bench known_map``: whole transfers through the identity, per output rule.

``python -m bench known_map [--sizes N ...] [--repeats 3] [--folder DIR]``

The meshes and groups of ``bench speed`` (the human at about each size, the
target stretched and bent, same connectivity, 24 groups). Each repeat
builds both shapes afresh and runs ``transfer_groups(..., map_mode="auto")``
end to end (spectra included), once with the default output rule
(``hybrid``: through the identity the groups are pulled back as they are,
and the target's spectrum, C and basis are skipped,
:func:`~ib_addon.transfer.pulls_back_through_known_map`) and once with the
paper's (``ib``, eq. 13). Printed: median seconds of each, their ratio, the
stages, and whether the hybrid output equals the source groups.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from ib_addon.settings import Settings
from ib_addon.shape import Shape
from ib_addon.transfer import transfer_groups
from .speed import deformed, groups_of, test_mesh


def timed_transfer(vertices, faces, target_vertices, groups, rule: str):
    """Seconds of one whole transfer between fresh shapes, its result, and the eigenpairs computed on the target."""
    target = Shape(target_vertices, faces)
    start = time.perf_counter()
    result = transfer_groups(Shape(vertices, faces), target, groups, Settings(output_rule=rule), map_mode="auto")
    return time.perf_counter() - start, result, target.spectrum_k


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench known_map", description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[13380, 214050], help="vertex counts (about)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--folder", default=None, help="where generated meshes are cached (default: bench speed's)")
    args = parser.parse_args(argv)
    folder = Path(args.folder or Path(tempfile.gettempdir()) / "ib_addon_bench_speed")
    folder.mkdir(parents=True, exist_ok=True)
    print(f"bench known_map: whole transfers through the identity (map auto), medians of {args.repeats}")
    for size in args.sizes:
        vertices, faces = test_mesh(size, folder)
        target_vertices = deformed(vertices)
        groups = groups_of(vertices)
        runs = {rule: [timed_transfer(vertices, faces, target_vertices, groups, rule) for _ in range(args.repeats)] for rule in ("hybrid", "ib")}
        median = {rule: float(np.median([seconds for seconds, _, _ in results])) for rule, results in runs.items()}
        copied = np.array_equal(runs["hybrid"][-1][1].weights, np.clip(np.stack(list(groups.values()), axis=1), 0.0, 1.0))
        print(f"\n{len(vertices)} vertices: hybrid {median['hybrid']:.2f} s, ib {median['ib']:.2f} s, "
              f"ratio {median['hybrid'] / median['ib']:.2f}; hybrid output equals the source groups: {copied}")
        print("  eigenpairs computed on the target: " + ", ".join(f"{rule} {results[-1][2]}" for rule, results in runs.items()))
        for rule, results in runs.items():
            stages = results[-1][1].report["seconds"]
            print(f"  {rule:6s} stages (last run): " + ", ".join(f"{name} {value:.2f}" for name, value in stages.items()))
    return 0
