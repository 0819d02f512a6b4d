"""Fixtures of the problem-family tests: a fresh temporary folder, removed
afterwards, and the shared data sets (tests on them skip when absent)."""
import os
import pathlib
import tempfile

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SHARED_DATA = pathlib.Path(os.environ.get("CERES_ASKER_SHARED_DATA",
                                          REPO.parent / "shared" / "data"))


@pytest.fixture
def workdir():
    with tempfile.TemporaryDirectory(prefix="ceres_asker_test_") as d:
        yield pathlib.Path(d)


def shared_file(*parts):
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is not available")
    return path
