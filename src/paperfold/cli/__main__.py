"""``python -m paperfold.cli``: the ``paperfold`` command."""

import sys

from paperfold.cli.main import main

sys.exit(main())
