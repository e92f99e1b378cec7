"""``python -m fluidrod``: the command line (:mod:`fluidrod.cli`)."""

import sys

from .cli import main

sys.exit(main())
