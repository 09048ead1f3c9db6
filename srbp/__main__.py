"""``python -m srbp``: the ``srbp`` command (the workflow runs it with its own interpreter)."""

import sys

from srbp.cli import main

sys.exit(main())
