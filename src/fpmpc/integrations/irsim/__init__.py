"""fpmpc in ir-sim (https://github.com/hanruihua/ir-sim), the Python robot simulator.

- :mod:`.world`: what fpmpc reads from an ir-sim environment (robot, obstacles, walls);
- :mod:`.convert`: an ir-sim world file to an fpmpc scenario and back;
- :mod:`.run`: fpmpc as the controller of a robot in an ir-sim world, ir-sim stepping the world.

ir-sim is an optional dependency (``pip install 'fpmpc[irsim]'``), imported on first use by
:func:`require_irsim`; the scenario-to-world direction of the converter needs no ir-sim.
"""

from __future__ import annotations

import contextlib
import io
from types import ModuleType

from fpmpc.errors import MissingDependencyError

#: The version of ir-sim this integration is written and tested against (the ``irsim`` extra).
IRSIM_VERSION = "2.12.0"


def require_irsim() -> ModuleType:
    """The ``irsim`` module, or a :class:`MissingDependencyError` naming the extra to install."""
    try:
        # ir-sim prints a line for every matplotlib backend it fails to load while importing
        with contextlib.redirect_stdout(io.StringIO()):
            import irsim
    except ImportError as err:
        raise MissingDependencyError(
            f"irsim: ir-sim is not installed ({err}); install it with: pip install 'fpmpc[irsim]' "
            f"(ir-sim=={IRSIM_VERSION})") from err
    return irsim
