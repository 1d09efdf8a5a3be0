import os

import pytest

os.environ.setdefault("NUMBA_NUM_THREADS", "2")


@pytest.fixture
def tmp_out(tmp_path):
    return tmp_path / "out"
