"""``python -m actionwords`` = the ``actionwords`` command."""

import sys

from actionwords.cli import main

sys.exit(main())
