import sys

from asi_design.cli import main

sys.exit(main())
