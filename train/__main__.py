"""Entry point of ``python -m train``."""

import sys

from train.cli import cli

if __name__ == "__main__":
    sys.exit(cli())
