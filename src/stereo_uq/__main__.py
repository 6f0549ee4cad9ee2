"""``python -m stereo_uq``: the command line (:mod:`stereo_uq.cli.main`; also the ``stereo-uq`` script)."""

import sys

from stereo_uq.cli.main import main

sys.exit(main())
