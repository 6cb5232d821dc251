"""``python -m paperfold.cli``: the ``paperfold`` command."""

import sys

from paperfold.cli import main

sys.exit(main())
