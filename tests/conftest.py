"""Test-suite set-up: one BLAS thread, as the command line uses (the models' dense
matrices are small; several OpenBLAS threads spin-wait badly on a loaded machine)."""

import pytest
import threadpoolctl


@pytest.fixture(autouse=True, scope="session")
def _single_blas_thread():
    with threadpoolctl.threadpool_limits(1):
        yield
