"""Baseline controllers that drive the same constant-speed robot as FPMPC.

Among them:

* :mod:`fpmpc.baselines.fpm`: the reactive fuzzy potential method alone (no horizon);
* :mod:`fpmpc.baselines.orca`: ORCA (RVO2 through ``pyrvo``) with the robot as a disc.

Each module exposes ``make(scenario) -> Controller``. ``fpm`` and ``orca`` decide a desired world
direction of motion and a desired attitude; :mod:`fpmpc.baselines.common` turns them into the
robot's inputs with one shared tracking law. The modules are imported only when used (some have
optional dependencies, e.g. CasADi), so this package imports none of them.
"""
