"""Outcome codes of the compiled loops and the names the summary rows give them.

The loops return small ints (numba-friendly); the Python side turns them into the names of each
scenario's ``OUTCOMES``. One table per loop, so the code and its meaning live in one place.
"""

from __future__ import annotations

# events of a relative state (sim.kernels.event): the tail sector (7.14), the collision disc (7.15)
NONE, TAIL, COLLISION = 0, 1, 2
INTERCEPT_NAMES = {NONE: "timeout", TAIL: "intercept", COLLISION: "collision"}

# sim.kernels.duel_loop
DUEL_TIMEOUT, BLUE_TAIL, RED_TAIL, DUEL_COLLISION = 0, 1, 2, 3
DUEL_NAMES = ("timeout", "blue_tail", "red_tail", "collision")

# flights to a waypoint: sim.navigation.compiled.fly_loop (chapter 11), sim.obstacles.compiled.fly_steps
# (chapters 5 and 8)
TIMEOUT, REACHED, COLLIDED = 0, 1, 2
FLIGHT_NAMES = ("timeout", "reached", "collided")
