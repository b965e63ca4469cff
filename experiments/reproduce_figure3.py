"""Reproduce the paper's Figure 3 with both controllers (what `make run` does): a thin wrapper.

Usage: python experiments/reproduce_figure3.py [--out results/latest] [--force] [--no-playback]
"""

import sys

from adonis_drake.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["reproduce", *sys.argv[1:]]))
