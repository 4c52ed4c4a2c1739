"""``python -m robustdesign.cli``: the ``robustdesign`` command."""
import sys

from . import main

sys.exit(main())
