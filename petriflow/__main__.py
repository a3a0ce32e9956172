import sys

from petriflow.cli import main

sys.exit(main())
