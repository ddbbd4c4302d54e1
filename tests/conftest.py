"""Shared fixtures: every test runs with a private bed cache."""

import pytest


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("GRANIMPACT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))
