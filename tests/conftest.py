"""Shared test setup."""


def pytest_configure(config):
    # benchsuite.tasks.metaworld silences this warning of the scripted experts at import, but
    # pytest resets the warning filters around each test; silence it for the whole session.
    config.addinivalue_line("filterwarnings", r"ignore:Constant\(s\) may be too high:UserWarning")
