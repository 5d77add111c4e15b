"""Benchmarks, test data and the demo, built from the bundled MakeHuman body.

They live in the repository beside the core (``ib_addon/``), import it,
and find their data from the repository (:mod:`bench.paths`); the
extension does not ship them. Run one as ``python -m bench NAME [args]``
from the checkout.
"""
