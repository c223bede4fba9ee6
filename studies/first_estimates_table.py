"""The table of first estimates in TN D-5592 ("Effect of poor observability").

Question: after one iteration of quasilinearization from zero, how far apart are the estimates of
the unknowns when the sunline is 30 deg from the orbit normal (Omega = 60) and when it lies in the
orbit plane (Omega = 0)? Paper: at Omega = 60 alpha_3 and d_1 come out "wildly" (-5.45 deg, 3.94),
perfect sun data brings them back (-1.24, 0.73), and dropping the three d leaves a sensible six.
Columns as read from the paper: Omega = 60 simulated 9, perfect 9, simulated 6; Omega = 0 simulated 9.
Index caution: the paper's alpha_2 is the roll offset, which is ggfit's alpha_1 (3-2-1 angles, 1 = roll);
ggfit's values are reported as is, in its own indices.

Thin script: the study lives in ggfit.studies.first_estimates_table. Run: MPLBACKEND=Agg python studies/first_estimates_table.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.first_estimates_table import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
