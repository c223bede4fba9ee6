"""Figure 7 of TN D-5592: predicting another sun-orbit geometry from a short-term estimate.

Question: fit at Omega = 60 (sunline 30 deg from the orbit normal; six unknowns, as the paper did
there) and predict Omega = 0, and fit at Omega = 0 (nine unknowns) and predict Omega = 60: how
large are the errors? Paper: "the pointing error was predicted to within nearly 0.1 deg, but the
prediction of the yaw motion was poor", and yaw from the Omega = 60 estimate was somewhat the better.

Thin script: the study lives in ggfit.studies.fig7_prediction. Run: MPLBACKEND=Agg python studies/fig7_prediction.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig7_prediction import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
