"""Figure 7 of TN D-5592: predicting another sun-orbit geometry from a short-term estimate.

Thin script: the study, its question and the paper's numbers live in ggfit.studies.fig7_prediction.
Run: MPLBACKEND=Agg python studies/fig7_prediction.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig7_prediction import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
