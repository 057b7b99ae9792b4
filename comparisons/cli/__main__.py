"""``python -m comparisons.cli``: the same as the ``prsa`` command."""

import sys

from comparisons.cli.main import main

sys.exit(main())
