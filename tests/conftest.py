"""Test-session setup: the Hypothesis profiles of the fuzz tests (tests/test_fuzz.py).

``large`` (the default, what CI runs) and ``fast`` (chosen by ``-m "not slow"``
or ``KAC_FUZZ_PROFILE=fast``) differ only in the corpus size of each
property; both are derandomized (the same examples in every run), keep no
example database and have no deadline (the first example may compile
kernels).
"""

import os

try:
    from hypothesis import HealthCheck, settings
except ImportError:  # the fuzz tests skip themselves without hypothesis
    settings = None

if settings is not None:
    for _name in ("fast", "large"):
        settings.register_profile(_name, derandomize=True, deadline=None, database=None,
                                  suppress_health_check=list(HealthCheck))


def pytest_configure(config):
    markexpr = config.getoption("markexpr", default="") or ""
    profile = os.environ.get("KAC_FUZZ_PROFILE") or ("fast" if "not slow" in markexpr else "large")
    os.environ["KAC_FUZZ_PROFILE"] = profile
    if settings is not None:
        settings.load_profile(profile)
