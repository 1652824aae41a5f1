import sys

from curvitrack.cli import main

if __name__ == "__main__":  # not when a spawned (Dask worker) process imports the main module
    sys.exit(main())
