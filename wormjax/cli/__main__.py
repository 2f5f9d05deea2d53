"""``python -m wormjax.cli`` runs the command line (as ``python -m wormjax`` does)."""

import sys

from wormjax.cli import main

sys.exit(main())
