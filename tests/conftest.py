"""Test-wide settings: property tests are derandomized, so a test never fails by chance.

Hypothesis draws the same examples on every run (`derandomize=True`) and keeps no example database,
so the suite gives the same verdict on a clean checkout, in CI and on a developer's machine.
"""

from hypothesis import settings

settings.register_profile("ggfit", derandomize=True, database=None, print_blob=True)
settings.load_profile("ggfit")
