"""ctest's fixture step: python3 make_small_run.py OUT (see conftest.py)."""

import shutil
import sys

from conftest import make_small_run

shutil.rmtree(sys.argv[1], ignore_errors=True)
make_small_run(sys.argv[1])
