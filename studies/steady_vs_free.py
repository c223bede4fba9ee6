"""Steady against free initial state (ggfit's choice; the paper's premise of steady motion).

Thin script: the study, its question and the paper's numbers live in ggfit.studies.steady_vs_free.
Run: MPLBACKEND=Agg python studies/steady_vs_free.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.steady_vs_free import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
