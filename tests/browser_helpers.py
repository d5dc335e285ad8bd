"""When the headless-browser tests run.

They need Debian's ``chromium``. Where it is missing they are skipped with a
reason that says how to install it, unless QUAD_DRAKE_REQUIRE_BROWSER=1 (set
by .ci/run, which installs Chromium): then a missing browser is a failure.
"""

import os

import pytest

from quad_drake.visualization.browser import find_chromium

REQUIRED = os.environ.get("QUAD_DRAKE_REQUIRE_BROWSER") == "1"

requires_browser = pytest.mark.skipif(
    not REQUIRED and find_chromium() is None,
    reason="headless Chromium is not installed (sudo apt-get install -y chromium); "
    "QUAD_DRAKE_REQUIRE_BROWSER=1 makes this a failure, as in CI",
)
