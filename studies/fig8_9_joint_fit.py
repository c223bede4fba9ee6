"""Figures 8 and 9 of TN D-5592: a joint fit of two geometries and its 24-hour predictions midway.

Thin script: the study, its question and the paper's numbers live in ggfit.studies.fig8_9_joint_fit.
Run: MPLBACKEND=Agg python studies/fig8_9_joint_fit.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig8_9_joint_fit import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
