"""Composed controllers built from one-on-one lookup tables (lookahead, multistep, assignment, tracking).

The public API (``dubins_nav.control.api``, docs/control.md): build a controller from table files
and call it with the current state to get a turn rate (rad/s) and a decision record, from your own
control loop::

    from dubins_nav.control import InterceptController
    ctl = InterceptController.from_table("tables/ch7_tailchase.h5")
    d = ctl((0.0, 0.0, 0.0), [(0.5, 0.2, 1.0), (-0.4, 0.8, 0.0)])
    d.u, d.red          # the turn rate (7.48) and the targeted red

The names below are imported on first use, so ``import dubins_nav.control.lookahead`` and the
command line do not pay for them.
"""

from __future__ import annotations

__all__ = ["InterceptController", "InterceptDecision", "ObstacleNavigator", "ObstacleDecision", "TeamController",
           "TeamDecision", "SearchNavigator", "SearchDecision", "ShadowTracker", "ShadowTrackerDecision",
           "SECTION_7_5_CANDIDATES", "TableError"]


def __getattr__(name: str):
    if name in __all__:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
