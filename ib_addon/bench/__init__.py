"""The benchmarks' former place: they live in the repository's top-level ``bench/`` folder.

Scripts that import ``ib_addon.bench.NAME`` still find ``bench/NAME.py``
when they run from a checkout; without the checkout this package is
empty. Neither ships in the extension.
"""

from pathlib import Path

_CHECKOUT_BENCH = Path(__file__).resolve().parents[2] / "bench"
if (_CHECKOUT_BENCH / "__init__.py").is_file():
    __path__.append(str(_CHECKOUT_BENCH))
