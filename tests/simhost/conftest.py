"""Markers of the simulator host's tests (`-m "not slow"` skips the minutes-long ones)."""


def pytest_configure(config) -> None:
    config.addinivalue_line("markers", "slow: takes minutes (e.g. the end-to-end `bench --quick` run)")
