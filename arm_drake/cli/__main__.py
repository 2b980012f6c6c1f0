"""``python -m arm_drake.cli``: the ``arm-drake`` command."""

import sys

from . import main

if __name__ == "__main__":
    sys.exit(main())
