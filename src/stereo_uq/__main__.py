import sys

from .advise import main

sys.exit(main())
