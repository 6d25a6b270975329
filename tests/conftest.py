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
