"""pytest plugin (pytest.ini: -p hypothesis_profiles): Hypothesis's profiles for this suite.

Locally every run draws new examples, so the property tests keep exploring. CI (`.ci/run`
sets CURTAINBOT_CI=1) draws the same examples every run: a submission lands or not on
its own merits, not on a first-ever draw. A case found locally is pinned with @example.
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CURTAINBOT_CI"):
    settings.load_profile("ci")
