"""Figure 4 of TN D-5592: error of the nine unknowns against the number of observations, case I.

Question: how many observations, 0.3 rad apart, are enough for the estimate of the unknowns to
stop changing? As the paper did, the readings of a perfect linear model (h(0) + H x, H the
fitting model's own, quantized like the instruments) are fitted in one iteration, for sun sensors
and for sun sensors with the horizon scanner; beside it, the Cramer-Rao standard deviations from
the exact H and the full nonlinear fit of the Table 1 actual satellite. Paper: "When the horizon
scanner was used, little change in the estimate of the unknowns occurred after about 50
observations"; with sun sensors alone 100 "appeared to be marginal"; the horizon scanner did not
improve alpha_2 and alpha_3.

Thin script: the study lives in ggfit.studies.fig4_observation_count. Run: MPLBACKEND=Agg python studies/fig4_observation_count.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig4_observation_count import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
