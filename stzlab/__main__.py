"""``python -m stzlab``: the signal handling goes in first, then the command."""

import sys

from .cli import _interrupt

_interrupt.install()

from .cli import main  # noqa: E402

sys.exit(main())
