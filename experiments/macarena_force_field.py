"""The Macarena by convergent force fields at the hands (paper Section 5): a thin wrapper on the library.

Usage: python experiments/macarena_force_field.py --out runs/force_field [--force] [--playback]
"""

import sys

from adonis_drake.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "--controller", "force-field", *sys.argv[1:]]))
