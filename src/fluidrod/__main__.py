"""``python -m fluidrod``: the command line (:mod:`fluidrod.apps.cli`)."""

import sys

from fluidrod.apps.cli import main

sys.exit(main())
