"""``python -m bench NAME [args]``: run ``bench.NAME``'s ``main(args)``."""

import sys

from ib_addon.cli import main

sys.exit(main(["bench", *sys.argv[1:]]))
