"""Figure 4 of TN D-5592: error of the nine unknowns against the number of observations, case I.

Thin script: the study, its question and the paper's numbers live in ggfit.studies.fig4_observation_count.
Run: MPLBACKEND=Agg python studies/fig4_observation_count.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig4_observation_count import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
