"""Where the benchmarks find the repository they run in, and its data."""

from __future__ import annotations

from pathlib import Path

#: The checkout: the folder that holds ``bench/``, ``data/`` and ``ib_addon/``.
REPOSITORY = Path(__file__).resolve().parents[1]

#: The bundled CC0 human (``data/makehuman/README.md``).
MAKEHUMAN_DATA = REPOSITORY / "data" / "makehuman"
