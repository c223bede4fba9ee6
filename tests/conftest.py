"""Test-wide settings: property tests are derandomized, so a test never fails by chance; the studies are found.

Hypothesis draws the same examples on every run (`derandomize=True`) and keeps no example database,
so the suite gives the same verdict on a clean checkout, in CI and on a developer's machine.
"""

import os
from pathlib import Path

from hypothesis import settings

# The study scripts live in the checkout's studies/ folder, whether ggfit is installed from it or not.
os.environ.setdefault("GGFIT_STUDIES_DIR", str(Path(__file__).resolve().parents[1] / "studies"))

settings.register_profile("ggfit", derandomize=True, database=None, print_blob=True)
settings.load_profile("ggfit")
