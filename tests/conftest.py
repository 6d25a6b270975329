"""Shared pytest set-up: the `slow` marker (off unless --run-slow) and small helpers."""

from __future__ import annotations

import pytest


def pytest_addoption(parser):
    parser.addoption(
        "--run-slow",
        action="store_true",
        default=False,
        help="also run the long physics runs marked slow",
    )


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-slow"):
        return
    skip = pytest.mark.skip(reason="slow physics run: use --run-slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


# Hypothesis profiles for the fuzz tests (tests/test_fuzz_*.py). "ci", the default, is bounded
# so that the fuzz suite runs in about a minute and is the same examples on every run
# (derandomize); "thorough" explores more and at random: HYPOTHESIS_PROFILE=thorough.
try:
    from hypothesis import HealthCheck, Phase, settings
except ImportError:  # hypothesis is in the test extras; without it the fuzz tests skip
    pass
else:
    _slow_ok = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much]
    # No "explain" phase: it imports libcst, whose import warns (an error under pytest's
    # filter) while a failure is being reported.
    _phases = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink]
    settings.register_profile(
        "ci",
        max_examples=50,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=_slow_ok,
        print_blob=True,
        phases=_phases,
    )
    settings.register_profile(
        "thorough",
        max_examples=500,
        deadline=None,
        suppress_health_check=_slow_ok,
        phases=_phases,
    )
    import os as _os
    import warnings as _warnings

    # Hypothesis imports libcst to write a failure's patch; that import warns
    # (mypy_extensions.TypedDict), which pytest's filter would turn into an internal error
    # in the middle of the failure report. Importing it once here, quietly, avoids that.
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore", DeprecationWarning)
        try:
            import libcst  # noqa: F401
        except ImportError:
            pass

    settings.load_profile(_os.environ.get("HYPOTHESIS_PROFILE", "ci"))
