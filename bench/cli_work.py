"""CPU seconds and nearest-neighbour work of the command line's transfer on the speed pairs of ``bench bodies``.

``python -m bench cli_work [--sizes 7000 13380] [--folder DIR]``

Each pair (:data:`bench.bodies.SPEED_PAIRS`, built by
:func:`bench.body_pairs.sized_pair` and written by
:func:`bench.bodies.write_inputs` into ``DIR/SIZE``, or ``DIR/SIZE_INDEX`` for a later pair of that
size, reused when there) runs
``ib_addon.cli.main(["transfer", …])`` in this process. Printed: the score
(the share of target vertices whose strongest part is right), the CPU
seconds (``time.process_time``) and wall seconds of the call, the report's
stages, and the work of the nearest-neighbour block products
(:func:`ib_addon.maps.nearest_by_products`: rows × points × dimension
multiply-adds, and how many products). On a shared machine the CPU seconds
vary from run to run and the work does not; run with
``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1`` for CPU seconds that compare.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from . import makehuman
from .bodies import SPEED_PAIRS, write_inputs
from .body_pairs import sized_pair


class ProductWork:
    """Counts the multiply-adds of :func:`ib_addon.maps.nearest_by_products` while installed."""

    def __init__(self):
        self.multiply_adds = 0
        self.products = 0

    def __enter__(self):
        from ib_addon import maps

        self._original = maps.nearest_by_products

        def counted(points32, squared, queries32):
            self.multiply_adds += points32.shape[0] * queries32.shape[0] * points32.shape[1]
            self.products += 1
            return self._original(points32, squared, queries32)

        maps.nearest_by_products = counted
        return self

    def __exit__(self, *exc):
        from ib_addon import maps

        maps.nearest_by_products = self._original


def pair_folder(folder: Path, index: int, size: int, source, target) -> Path:
    """``folder/SIZE`` (``folder/SIZE_INDEX`` for a later pair of the same size) with the pair's files and its
    target labels, written unless there."""
    first = next(i for i, (other, _, _) in enumerate(SPEED_PAIRS) if other == size)
    place = folder / (str(size) if index == first else f"{size}_{index}")
    if not (place / "target_labels.npy").exists():
        place.mkdir(parents=True, exist_ok=True)
        pair = sized_pair(size, source, target, seed=index)  # the seeds of a --speed-only run
        write_inputs(pair, place)
        np.save(place / "target_labels.npy", pair.target_labels)
    return place


def run_pair(place: Path) -> dict:
    """The transfer of one written pair through ``ib_addon.cli.main``: score, seconds, stages and work."""
    from ib_addon import cli

    arguments = ["transfer", str(place / "source.obj"), str(place / "target.obj"), "--groups", str(place / "parts.npz"),
                 "--out", str(place / "out.npz"), "--report", str(place / "report.json")]
    with ProductWork() as work:
        wall, cpu = time.perf_counter(), time.process_time()
        status = cli.main(arguments)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    with np.load(place / "out.npz") as data:
        weights = np.stack([data[name] for name in makehuman.part_names()], axis=1)
    predicted = np.where(weights.max(axis=1) > 0, np.argmax(weights, axis=1), -1)
    report = json.loads((place / "report.json").read_text())
    return {"status": status, "score": float(np.mean(predicted == np.load(place / "target_labels.npy"))),
            "cpu": cpu, "wall": wall, "stages": report.get("seconds", {}),
            "multiply_adds": work.multiply_adds, "products": work.products}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench cli_work", description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[7000, 13380], help="speed pairs to run")
    parser.add_argument("--folder", default="/tmp/ib_cli_work", help="where the pairs' files are written and kept")
    args = parser.parse_args(argv)
    for index, (size, source, target) in enumerate(SPEED_PAIRS):
        if size not in args.sizes:
            continue
        figures = run_pair(pair_folder(Path(args.folder), index, size, source, target))
        stages = ", ".join(f"{name} {value:.2f}" for name, value in figures["stages"].items())
        name = f"{source[0]}:{source[1] or 'rest'} -> {target[0]}:{target[1] or 'rest'}"
        print(f"{size} ({name}): score {figures['score']:.4f}, CPU {figures['cpu']:.2f} s, wall {figures['wall']:.2f} s, "
              f"NN work {figures['multiply_adds'] / 1e9:.1f} G multiply-adds in {figures['products']} products "
              f"(status {figures['status']})\n  stages: {stages}", flush=True)
    return 0
