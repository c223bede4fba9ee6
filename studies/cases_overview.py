"""The paper's cases I-IV side by side: record, observability, nine-unknown fit and prediction.

Thin script: the study, its question and the paper's numbers live in ggfit.studies.cases_overview.
Run: MPLBACKEND=Agg python studies/cases_overview.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.cases_overview import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
