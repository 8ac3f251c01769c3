"""``python -m hyauto`` runs the command line."""

import sys

from hyauto.cli import main

sys.exit(main())
