"""Modules imported on first use: the derivations (derive/) take seconds to import, and every pytest-xdist
worker collects every test module, so a test module that needs one names it here and only the worker
that runs its tests pays for it."""
import importlib


class LazyModule:
    """A module imported at the first attribute read."""

    def __init__(self, name: str):
        self._name = name

    def __getattr__(self, attr):
        if attr.startswith("_"):  # what pytest's collection probes on every module global (__wrapped__,
            raise AttributeError(attr)  # _mock_name, ...): answered without the import, or each worker derives
        return getattr(importlib.import_module(self._name), attr)
