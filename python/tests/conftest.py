"""Shared fixtures. The demonstrations come from the on-disk cache in ``IMITGYM_CACHE`` (the
Makefile points it at ``target/imitgym-cache``), so seeds the Rust tests used are fast."""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "concurrency: uses threads, child processes, signals or Ray; `make test-stress` runs "
        "these many times in a random order",
    )


@pytest.fixture(scope="session")
def short_task() -> str:
    """A task file of ten-step box-goal episodes."""
    return str(DATA / "short.toml")
