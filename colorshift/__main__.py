import sys

from colorshift.cli import main

sys.exit(main())
