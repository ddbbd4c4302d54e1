"""Shared fixtures: the whole session uses a private, empty bed cache."""

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def _private_cache(tmp_path_factory):
    old = os.environ.get("GRANIMPACT_CACHE")
    os.environ["GRANIMPACT_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if old is None:
        os.environ.pop("GRANIMPACT_CACHE", None)
    else:
        os.environ["GRANIMPACT_CACHE"] = old
