"""The rigid-body premise of TN D-5592: a bending truth, a rigid fitting model (beyond the paper).

Thin script: the study, its question and the paper's numbers live in ggfit.studies.rigid_body_premise.
Run: MPLBACKEND=Agg python studies/rigid_body_premise.py [OUT_DIR] [--reduced]
"""

import sys

from ggfit.studies.rigid_body_premise import main

if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--reduced"]
    print(main(args[0] if args else "study-output", reduced="--reduced" in sys.argv[1:]))
