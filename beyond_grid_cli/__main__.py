import sys

from beyond_grid_cli.main import main

sys.exit(main())
