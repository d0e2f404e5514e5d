"""``python -m washsim3d`` is the ``washsim3d`` command."""

import sys

from washsim3d.cli import main

sys.exit(main())
