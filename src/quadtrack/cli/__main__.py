"""``python -m quadtrack.cli``: the ``quadtrack`` command."""

import sys

from quadtrack.cli import main

sys.exit(main())
