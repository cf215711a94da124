"""Scenarios: the schema and strict loading, the generator families, the built-in files.

Importing the package registers the reactive families of :mod:`fpmpc.scenarios.crowdnav` with the
generator (:data:`fpmpc.scenarios.generator.REACTIVE_BUILDERS`).
"""

from fpmpc.scenarios import crowdnav as crowdnav
