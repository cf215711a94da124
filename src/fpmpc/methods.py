"""The methods a run can use, by name: FPMPC with either obstacle model, and the baselines.

Each method is a factory ``Scenario -> Controller``. Baselines are named as ``module:function`` and
imported only when used, so that their optional dependencies (CasADi) are needed only by
the runs that ask for them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING

from fpmpc.errors import ParameterError
from fpmpc.method.controller import FPMPC, Controller

if TYPE_CHECKING:
    from fpmpc.scenarios.scenario import Scenario

Factory = Callable[["Scenario"], Controller]


def _proposed(scenario: Scenario) -> Controller:
    return FPMPC(scenario.robot, scenario.controller, "swept")


def _conventional(scenario: Scenario) -> Controller:
    return FPMPC(scenario.robot, scenario.controller, "current")


#: Method name -> factory, or "module:function" of a factory imported on first use.
METHODS: dict[str, Factory | str] = {
    "proposed": _proposed,
    "conventional": _conventional,
    "crowd": "fpmpc.method.crowd:make",
    "fpm": "fpmpc.baselines.fpm:make",
    "orca": "fpmpc.baselines.orca:make",
    "nmpc": "fpmpc.baselines.nmpc:make",
}


def method_names() -> list[str]:
    return list(METHODS)


def factory(method: str) -> Factory:
    """The factory of ``method``, its module imported if it is a baseline; a clear error names an
    unknown method or a baseline's missing package."""
    try:
        entry = METHODS[method]
    except KeyError:
        raise ParameterError(f"method: unknown method {method!r}; use one of {method_names()}") from None
    if isinstance(entry, str):
        module, _, name = entry.partition(":")
        try:
            entry = getattr(importlib.import_module(module), name)
        except ImportError as err:
            raise ParameterError(
                f"method: {method!r} needs {err.name or 'an optional package'}, which is not "
                "installed; install the baselines with: pip install 'fpmpc[baselines]'") from err
    return entry


def make_controller(scenario: Scenario, method: str) -> Controller:
    """A fresh controller of ``method`` for ``scenario``."""
    return factory(method)(scenario)
