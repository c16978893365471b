"""``python -m sandsim.bench slug|charge``: the timing benchmark (:mod:`sandsim.quality.timing`)."""

import sys

from .quality.timing import main

if __name__ == "__main__":
    sys.exit(main())
