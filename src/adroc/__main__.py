"""``python -m adroc``."""

import sys

from adroc.cli import main

sys.exit(main())
