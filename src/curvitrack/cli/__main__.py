import sys

from curvitrack.cli import main

sys.exit(main())
