"""The Macarena by joint-space PD torque control (paper Section 6): a thin wrapper on the library.

Usage: python experiments/macarena_joint_torque.py --out runs/joint_torque [--force] [--playback]
"""

import sys

from adonis_drake.app.cli import main

if __name__ == "__main__":
    sys.exit(main(["run", "--controller", "joint-torque", *sys.argv[1:]]))
