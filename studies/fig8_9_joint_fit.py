"""Figures 8 and 9 of TN D-5592: a joint fit of two geometries and its 24-hour predictions midway.

Question: fit 50 observations at Omega = 60 deg (case II, gamma = 30) and 50 at Omega = 0 (case I,
gamma = 90) as one data sample sharing the nine unknowns, each record with its own steady motion:
how well does it fit each record, and how well does it predict a day at the midway geometries,
Omega = 30, lambda = 0 (case III, equinox) and case IV (solstice, gamma about 60)? Paper: roll and
pitch fitted as well as from 100 observations of one geometry, yaw error "about doubled" but much
smaller than in figure 7; in the predictions, roll and pitch errors of the same size as in a fit,
yaw about twice that with a 24-hour variation (a dipole error).

Thin script: the study lives in ggfit.studies.fig8_9_joint_fit. Run: MPLBACKEND=Agg python studies/fig8_9_joint_fit.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.fig8_9_joint_fit import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
