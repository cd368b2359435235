"""``python -m kinsieve.cli``: the ``kinsieve`` command."""

import sys

from .command import main

sys.exit(main())
