"""Data span (beyond the paper): attitude error and standard errors against the orbits of data, case I.

Thin script: the study, its question and the paper's numbers live in ggfit.studies.data_span.
Run: MPLBACKEND=Agg python studies/data_span.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.data_span import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
