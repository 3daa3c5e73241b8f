"""``python -m cachetraj``: the command line (:func:`cachetraj.cli.main`)."""

import sys

from cachetraj.cli import main

if __name__ == "__main__":
    sys.exit(main(prog="python -m cachetraj"))
