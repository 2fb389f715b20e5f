"""`python -m liveview`: the live view server (`liveview.server`)."""

import sys

from liveview.server import main
from protocol.cli_errors import run_main

if __name__ == "__main__":
    sys.exit(run_main("liveview", main))
