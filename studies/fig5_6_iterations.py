"""Figures 5 and 6 of TN D-5592: nonlinearity of the first estimates and convergence of the iteration.

Thin script: the study, its question and the paper's numbers live in ggfit.studies.fig5_6_iterations.
Run: MPLBACKEND=Agg python studies/fig5_6_iterations.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig5_6_iterations import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
