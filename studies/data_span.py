"""Data span (beyond the paper): attitude error and standard errors against the orbits of data, case I.

Question: with sun sensors alone and one observation every 0.3 rad, how do the attitude error of
the fit and the standard errors of the nine unknowns fall as the data span grows from a few
orbits to ten (the paper stopped at 100 observations, about 4.8 orbits)? For independent readings
of equal information the standard errors fall as 1/sqrt(N); the Cramer-Rao standard deviations
from the exact H at p = 0 are shown beside the fits' own.

Thin script: the study lives in ggfit.studies.data_span. Run: MPLBACKEND=Agg python studies/data_span.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.data_span import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
