"""Suite-wide: the flight pool (tests/pool.py) stops with the session."""

from collections.abc import Iterator

import pytest

from tests import pool


@pytest.fixture(scope="session", autouse=True)
def _flight_pool() -> Iterator[None]:
    yield
    pool.shutdown()
