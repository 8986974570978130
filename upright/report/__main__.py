"""``python -m upright.report MULTIRUN_DIR [--out DIR]``."""

import sys

from upright.report.cli import main

if __name__ == "__main__":
    sys.exit(main())
