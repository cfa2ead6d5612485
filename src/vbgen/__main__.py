"""``python -m vbgen`` is the same as the ``vbgen`` command.

``python -m`` puts the working directory first on ``sys.path``; it is taken off again here,
before anything else of vbgen is imported, so a file in the folder a run starts from (a
``numpy.py``, a module a scenario or ``--run-fn`` names) is never imported by accident. The
``vbgen`` console script does not put the working directory on the path at all (its first
entry is the script's own folder). Only ``vbgen/__init__.py`` ran before this, and it imports
nothing.
"""

import os
import sys

if (not sys.flags.safe_path and sys.path
        and os.path.realpath(sys.path[0] or os.curdir) == os.path.realpath(os.getcwd())):
    del sys.path[0]

from vbgen.cli import console_main  # imported only once the path is safe

console_main()
