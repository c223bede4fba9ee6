"""Steady against free initial state (ggfit's choice; the paper's premise of steady motion).

Question: does treating the state at the first reading as the model's own settled motion (steady,
nine unknowns) rather than as eight more unknowns (free, seventeen) change the attitude error and
the standard errors of the unknowns? The paper analyses "the steady-state motion ... determined
solely by environmental disturbances", which is the steady treatment.

Thin script: the study lives in ggfit.studies.steady_vs_free. Run: MPLBACKEND=Agg python studies/steady_vs_free.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.steady_vs_free import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
