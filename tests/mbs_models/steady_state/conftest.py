"""Fixtures of the harmonic-balance tests.

The matrices here are small (N <= a few hundred); multi-threaded BLAS only adds
overhead on a shared machine, so the tests run with one BLAS thread.
"""

import pytest
from threadpoolctl import threadpool_limits


@pytest.fixture(autouse=True, scope="module")
def _single_blas_thread():
    with threadpool_limits(1):
        yield
