"""The table of first estimates in TN D-5592 ("Effect of poor observability").

Thin script: the study, its question and the paper's numbers live in ggfit.studies.first_estimates_table.
Run: MPLBACKEND=Agg python studies/first_estimates_table.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.first_estimates_table import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
