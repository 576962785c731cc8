"""``python -m ctgen`` is ``ctgen``."""

import sys

from ctgen.commands import main

sys.exit(main())
