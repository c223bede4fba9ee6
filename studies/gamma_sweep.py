"""Observability against gamma, the sunline's angle to the orbit normal (TN D-5592, "Observability").

Question: how do the condition of H and the Cramer-Rao standard deviations of the unknowns vary as
the sunline swings from the orbit normal (gamma = 0) into the orbit plane (90 deg), for nine and
for six (alpha, m) unknowns, sun sensors alone? Paper: at gamma = 0 the list is unobservable by any
instruments (d and alpha indistinguishable), and even the six are not solvable from sun sensors; the
problem is poorly conditioned "even when the orbit normal was as far as 30 deg from the sunline".

Thin script: the study lives in ggfit.studies.gamma_sweep. Run: MPLBACKEND=Agg python studies/gamma_sweep.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.gamma_sweep import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
