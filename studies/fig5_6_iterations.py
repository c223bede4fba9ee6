"""Figures 5 and 6 of TN D-5592: nonlinearity of the first estimates and convergence of the iteration.

Question: case I (Omega = 0), sun sensors, nine unknowns, truth Table 1 "actual". Starting at
zero, how far is the linear prediction of the attitude (reference motion + A(t) dx) from the
motion integrated with the estimated unknowns, for the first and the second estimate (figure 5)?
How do the unknowns converge with the iterations, by quasilinearization and by multiple shooting
(figure 6), and how does the estimated dipole compare with the true one? Paper: "the nonlinearity
is evident in the first estimate", "the second estimate eliminated the errors from nonlinearity,
for all practical purposes", "a third estimate produced no further change in the unknowns", and
the estimated dipole differs from the true one, "the largest component being underestimated by
roughly 50 percent".

Thin script: the study lives in ggfit.studies.fig5_6_iterations. Run: MPLBACKEND=Agg python studies/fig5_6_iterations.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig5_6_iterations import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
