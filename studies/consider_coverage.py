"""Consider covariance on hidden satellites and the joint II,I -> III prediction (issue 14).

Thin script: the study, its question and the measured numbers live in ggfit.studies.consider_coverage.
Run: MPLBACKEND=Agg python studies/consider_coverage.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.consider_coverage import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
