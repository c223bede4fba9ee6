import sys

from ggfit.cli import main

sys.exit(main())
