import sys

from graspsim.cli import main

sys.exit(main())
