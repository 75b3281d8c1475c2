"""``python -m sim.capture generate|info|verify ...``: the ``panonav dataset`` commands alone."""

import sys

from sim.capture.cli import main

if __name__ == "__main__":
    sys.exit(main())
