"""Test configuration: hypothesis runs derandomized, so that CI sees the same examples every run."""

from hypothesis import settings

settings.register_profile("fpmpc", derandomize=True, print_blob=True)
settings.load_profile("fpmpc")
