"""Figure 3 of TN D-5592: errors of the estimated attitude over the data sample, case I.

Question: with Omega = 0, lambda = 0 (sunline in the orbit plane), how close does the fitted
motion come to the true motion, for solar aspect sensors alone, with a horizon scanner, and with
a damper angle indicator? Paper: "within 0.1 deg except for a few points in yaw", and no
improvement from adding either instrument. Sun+damper is fitted with the nine unknowns and with
the ten (plus the damper spring bias theta_ds, which the paper says must then be an unknown).

Thin script: the study lives in ggfit.studies.fig3_estimation_errors. Run: MPLBACKEND=Agg python studies/fig3_estimation_errors.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig3_estimation_errors import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
