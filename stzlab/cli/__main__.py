"""``python -m stzlab.cli``: the signal handling goes in first, then the command."""

import sys

from . import _interrupt

_interrupt.install()

from . import main  # noqa: E402

sys.exit(main())
