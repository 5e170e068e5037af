"""``python -m musco`` is the ``musco`` command."""

import sys

from .cli import main

sys.exit(main())
