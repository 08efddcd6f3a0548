"""``python -m semiotics``."""

import sys

from semiotics.cli import main

sys.exit(main())
