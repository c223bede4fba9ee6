"""Observability against gamma, the sunline's angle to the orbit normal (TN D-5592, "Observability").

Thin script: the study, its question and the paper's numbers live in ggfit.studies.gamma_sweep.
Run: MPLBACKEND=Agg python studies/gamma_sweep.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.gamma_sweep import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
