"""Shared test setup."""

import pytest
import torch


def pytest_configure(config):
    # benchsuite.tasks.metaworld silences this warning of the scripted experts at import, but
    # pytest resets the warning filters around each test; silence it for the whole session.
    config.addinivalue_line("filterwarnings", r"ignore:Constant\(s\) may be too high:UserWarning")


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """Unit tests run on one core (with OMP_NUM_THREADS=1): deterministic and comparable."""
    torch.set_num_threads(1)
