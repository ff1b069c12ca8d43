import sys

from beyond_grid.cli import main

sys.exit(main())
