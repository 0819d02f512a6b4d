"""Fixtures of the problem-family tests: a fresh temporary folder, removed
afterwards, the shared data sets (tests on them skip when absent),
Python's own Ctrl-C handler and a Ctrl-C sent during a solve."""
import os
import pathlib
import signal
import tempfile
import threading

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SHARED_DATA = pathlib.Path(os.environ.get("CERES_ASKER_SHARED_DATA",
                                          REPO.parent / "shared" / "data"))


@pytest.fixture(autouse=True, scope="session")
def python_sigint_handler():
    """The Ctrl-C tests send SIGINT to this process. A job a shell starts in
    the background begins with SIGINT ignored, and Python then installs no
    handler, so the signal would be dropped and a solve of 10^6 iterations
    would run on (measured: a CI run launched with `nohup … &` sat in that
    test for 13 minutes). Give every test the handler a terminal gives."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture
def ctrl_c_after_iteration_1():
    """A callback= for a solve: at the end of iteration 1 it starts a timer
    that sends SIGINT to this process 0.05 s later, while the solve runs on
    (mostly in C++ without the GIL). Started by the solve itself, the timer
    does not race the solve's set-up, as a timer started before the call
    did (a 0.5 s timer against a solve of 0.52 s): the solves that use it
    run on by themselves for 1.0–2.0 s after iteration 1 (2-core VM)."""
    timer = threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT))

    def callback(info):
        if info["iteration"] == 1:
            timer.start()
    yield callback
    timer.cancel()


@pytest.fixture
def workdir():
    with tempfile.TemporaryDirectory(prefix="ceres_asker_test_") as d:
        yield pathlib.Path(d)


def shared_file(*parts):
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is not available")
    return path
