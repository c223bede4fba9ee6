"""Figure 3 of TN D-5592: errors of the estimated attitude over the data sample, case I.

Thin script: the study, its question and the paper's numbers live in ggfit.studies.fig3_estimation_errors.
Run: MPLBACKEND=Agg python studies/fig3_estimation_errors.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig3_estimation_errors import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
