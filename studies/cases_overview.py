"""The paper's cases I-IV side by side: record, observability, nine-unknown fit and prediction.

Question: for each sun-orbit geometry of TN D-5592 (I: Omega = 0, lambda = 0, sunline in the orbit
plane; II: 60, 0, sunline 30 deg from the orbit normal; III: 30, 0, 60 deg; IV: 120, 90, about
-60 deg), with sun sensors alone, 100 observations, Table 1 actual as the truth and Table 1
assumed with the nine unknowns as the fitting model: how many sun readings are there, how well
conditioned are the nine, how close is the fitted motion to the truth, and how well does each
case's fit predict the next case's geometry over 24 hours? Paper: case I fits "within 0.1 deg
except for a few points in yaw" (fig. 3); at Omega = 60 the problem is poorly conditioned and the
first estimates of alpha_3 and d_1 come out "wildly" (table of first estimates); prediction into
another geometry keeps the pointing "within nearly 0.1 deg" but the yaw is poor (fig. 7); the
paper shows no fit of its own for III and IV, only predictions at gamma ~ 60 deg from a joint fit
(fig. 9: roll and pitch errors of the size of a single-sample fit, yaw about twice).

Thin script: the study lives in ggfit.studies.cases_overview. Run: MPLBACKEND=Agg python studies/cases_overview.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.cases_overview import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
