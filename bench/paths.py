"""Where the benchmarks find the repository they run in, and its data."""

from __future__ import annotations

import compileall
from pathlib import Path

#: The checkout: the folder that holds ``bench/``, ``data/`` and ``ib_addon/``.
REPOSITORY = Path(__file__).resolve().parents[1]

#: The bundled CC0 human (``data/makehuman/README.md``).
MAKEHUMAN_DATA = REPOSITORY / "data" / "makehuman"


def compile_package() -> None:
    """Write ``ib_addon``'s bytecode (``__pycache__``) before timed runs of the command line.

    An installed package has it (pip compiles at install; Python writes it
    on the first import and reads it after), so a user's runs do not compile
    the sources. A checkout run with ``PYTHONDONTWRITEBYTECODE`` set never
    gets it, and each timed run would compile every module again: about
    0.1 s of a run's start, which pyFM, imported once in the benchmark's own
    process, never pays.
    """
    compileall.compile_dir(str(REPOSITORY / "ib_addon"), quiet=1)
