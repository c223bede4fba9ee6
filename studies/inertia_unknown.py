"""The optional moment corrections dI11, dI33 (beyond the paper: its caveat on alpha).

Thin script: the study, its question and the paper's numbers live in ggfit.studies.inertia_unknown.
Run: MPLBACKEND=Agg python studies/inertia_unknown.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.inertia_unknown import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
