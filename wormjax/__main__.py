"""``python -m wormjax`` runs the command line."""

import sys

from wormjax.cli import main

sys.exit(main())
