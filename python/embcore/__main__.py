"""``python -m embcore``: the command line."""

import sys

from embcore.cli import main

sys.exit(main())
