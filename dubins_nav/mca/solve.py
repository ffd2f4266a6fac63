"""Value iteration and policy evaluation on a Chain: orchestration around the sweep kernels."""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from . import gauss_seidel
from .aitken import Extrapolator
from .chain import PERIODIC, Chain
from .ranks import WHOLE, Part
from .stopping import contraction, error_estimate

Progress = Callable[[int, float], None]
EPS64 = float(np.finfo(np.float64).eps)


@dataclass(frozen=True)
class SolverStats:
    """How a solve went. ``residual`` is the last sweep's max |dV|; ``error_estimate`` extrapolates
    it with the observed contraction rate rho, ``residual * rho / (1 - rho)`` (inf if rho >= 1)."""

    sweeps: int
    residual: float
    seconds: float
    tolerance: float
    converged: bool
    error_estimate: float
    method: str
    stop: str = "residual"
    cycles: int = 0
    work: float = 0.0
    # the estimate of the distance from the continuous problem (dubins_nav/discretisation.py),
    # where the coarse-to-fine ladder gave one: its attributes
    discretisation: dict | None = None
    # the MPI ranks the solve ran on (mca/ranks.py), and on more than one this rank's halo
    # exchanges and the seconds they took
    ranks: int = 1
    halo: tuple[int, float] | None = None

    def as_attrs(self) -> dict:
        return {"sweeps": self.sweeps, "residual": self.residual, "seconds": self.seconds,
                "tolerance": self.tolerance, "converged": self.converged,
                "error_estimate": self.error_estimate, "method": self.method, "stop": self.stop,
                "cycles": self.cycles, "work": self.work or float(self.sweeps), "ranks": self.ranks,
                **({} if self.halo is None else {"halo_exchanges": self.halo[0], "halo_seconds": self.halo[1]}),
                **(self.discretisation or {})}


@dataclass(frozen=True)
class Result:
    """V: grid-shaped float64; policy: grid-shaped int8 control indices; controls: the chain's
    control values, indexed by the policy."""

    V: np.ndarray
    policy: np.ndarray
    controls: np.ndarray
    stats: SolverStats

    @property
    def control(self) -> np.ndarray:
        """The policy's control values, grid-shaped float64, made on each call: not kept beside
        the value while a time table is solved (8 bytes a cell, 0.4 GiB on chapter 11's grid)."""
        return self.controls[self.policy]


def _use_zebra(chain: Chain, order: str) -> bool:
    if order == "lexicographic":
        return False
    n0 = chain.grid.shape[0]
    ok = n0 >= 4 and not (chain.lo_mode[0] == PERIODIC and n0 % 2)
    if order == "zebra":
        if not ok:
            raise ValueError("zebra order needs axis 0 with >= 4 points (even if periodic)")
        return True
    # parallel sweeps pay only on grids big enough to amortise the thread start-up
    return ok and chain.grid.size >= 20_000 and numba.get_num_threads() > 1


def initial_values(chain: Chain, V0) -> np.ndarray:
    """A solve's first iterate (flat): ``V0`` (None: 0; a number or an array of the grid's shape,
    broadcast and copied; or a callable returning a fresh float64 array of the grid's shape, which
    the solve keeps without a copy: the coarse-to-fine start's resampled values, 8 bytes a cell
    less at the peak), with the terminal cells at their terminal values."""
    if callable(V0):
        V = V0().reshape(-1)
        if V.dtype != np.float64 or V.size != chain.grid.size:
            raise ValueError(f"V0() gave {V.dtype} of {V.size} cells; expected float64 of {chain.grid.size}")
    elif V0 is None:
        V = np.zeros(chain.grid.size)
    else:
        V = np.broadcast_to(np.asarray(V0, dtype=float), chain.grid.shape).ravel().copy()
    # terminal_value is usually a broadcast view (Chain): copied where terminal, never whole
    np.copyto(V.reshape(chain.grid.shape), chain.terminal_value, where=chain.terminal)
    chain.part.exchange(V)  # on MPI ranks: the halo rows from their owners
    return V


def _rate(history: list[float], window: int = 40) -> float:
    """Observed contraction per sweep from the residual history (geometric mean of the ratios)."""
    if len(history) <= window or history[-1] <= 0 or history[-1 - window] <= 0:
        return math.nan
    return (history[-1] / history[-1 - window]) ** (1.0 / window)


def _sweeper(chain: Chain, method: str, order: str, policy: np.ndarray | None = None):
    """The in-place sweep ``(V, policy, improve, forward) -> max |dV|`` of a method (``_local_sweeper``).
    On MPI ranks (``chain.part``, mca/ranks.py) each sweep of the rank's slab is followed by the
    halo exchange, and its change is the largest over the ranks; so is that of the fixed-policy
    sweeps its ``hold`` gives."""
    sweep = _local_sweeper(chain, method, order, policy)
    part = chain.part
    if not part.distributed:
        return sweep

    def exchanged(one):
        given = getattr(one, "given", None)

        def swept(V, *args):
            if given is not None:  # its halo cells' values as its constants (Operator.take)
                given(V)
            change = one(V, *args)
            part.exchange(V)
            return part.max(change)
        return swept

    out = exchanged(sweep)
    if hasattr(sweep, "hold"):
        out.hold = lambda policy: exchanged(sweep.hold(policy))
    return out


def _local_sweeper(chain: Chain, method: str, order: str, policy: np.ndarray | None = None):
    """The in-place sweep of one process (or one rank's slab). ``policy``: every sweep evaluates
    that one policy (the line method then sweeps the compact one-policy operator, and ignores the
    policy it is passed)."""
    if method == "gauss-seidel":
        if chain.mirrored:
            from .operator import UnsupportedChain

            raise UnsupportedChain("point Gauss-Seidel has no kernel for mirror ends (method line has)")
        kernel = gauss_seidel.sweep_zebra if _use_zebra(chain, order) else gauss_seidel.sweep
        args = chain.kernel_args
        return lambda V, policy, improve, forward: kernel(V, policy, improve, *args, forward)
    if method == "point":
        from .operator import Operator

        op = Operator.of(chain)
        zebra = op.zebra_ok(order)
        return lambda V, policy, improve, forward: op.point(V, policy, improve, forward, zebra)  # noqa: E731
    if method == "line":
        from .operator import Operator

        if policy is not None and len(chain.grid.axes) <= 3:
            op = Operator.of(chain, policy)
            zebra = op.zebra_ok(order)
            sweep = lambda V, policy, improve, forward: op.relax(V, None, False, forward, zebra)  # noqa: E731
            sweep.given = lambda V: op.take(V, chain.part)
            return sweep
        op = Operator.of(chain)
        zebra = op.zebra_ok(order)
        sweep = lambda V, policy, improve, forward: op.relax(V, policy, improve, forward, zebra)  # noqa: E731
        if op.form == "stencil":
            follower: list = []  # built on first use: only evaluations and modified policy iteration sweep it

            def hold(policy):
                if not follower:
                    follower.extend(op.follower())
                one, follow = follower
                follow(policy)  # once per policy: its scan of every cell cost 0.1 ms a sweep
                held = lambda V, forward: one.relax(V, None, False, forward, zebra)  # noqa: E731
                held.given = lambda V: one.take(V, chain.part)
                return held

            sweep.hold = hold
        return sweep
    raise ValueError(f"unknown method {method!r} (gauss-seidel, point, line)")


def _evaluator(sweep):
    """``hold(policy)``: the fixed-policy sweep ``(V, forward) -> max |dV|`` of the controls
    ``policy`` holds at the call, by a method's sweep: its cheaper one-policy sweep where it has one
    (the stencil form's follower), else its own with the controls held (which reads ``policy``
    as it is then: hold it again after a Bellman sweep changes it)."""
    return getattr(sweep, "hold", None) or (lambda policy: lambda V, forward: sweep(V, policy, False, forward))


def _run(chain: Chain, V: np.ndarray, policy: np.ndarray, improve: bool, tol: float, max_sweeps: int,
         policy_sweeps: int, order: str, progress: Progress | None, method: str, extrapolate: bool,
         sweep_method: str = "gauss-seidel", stop: str = "residual", sweep=None,
         handover: bool = False) -> Result:
    """The plain sweeps of a solve and their stop. ``handover``: started where an accelerated
    phase (BiCGSTAB, policy iteration) left off, so stop no sooner than FINISH_SWEEPS, and where
    every change since is rounding noise assume the plain rate ROUNDING_RHO."""

    min_sweeps = FINISH_SWEEPS if handover else (MPI_MIN_SWEEPS if policy_sweeps else 0)
    sweep = _sweeper(chain, sweep_method, order) if sweep is None else sweep
    part = chain.part
    free = ~chain.terminal.ravel()
    extra = Extrapolator(free, part) if extrapolate else None
    history: list[float] = []
    hold = _evaluator(sweep)
    t0 = time.perf_counter()
    sweeps, residual, forward, jumped, rho_min = 0, math.inf, True, 0, 0.0
    rho_before, err, floor = math.nan, math.inf, 0.0
    # the rounding floor's scale max|V|, refreshed near rounding; vbound >= max|V| meanwhile (a
    # sweep moves no value by more than its residual), so a solve from V = 0 finds its scale too
    vmax = vbound = part.absmax(V)
    while sweeps < max_sweeps:
        residual = sweep(V, policy, improve, forward)
        sweeps += 1
        forward = not forward
        history.append(residual)
        if progress is not None:
            progress(sweeps, residual)
        if not math.isfinite(residual):
            break
        # stop "error": the change extrapolated with the observed contraction over sweep pairs
        # (a forward and a backward sweep differ) is below tol, judged only on sweeps since the
        # last extrapolation jump; "residual": the change itself
        if stop == "error":
            since = history[-(sweeps - jumped):] if sweeps > jumped else []
            vbound += residual
            if residual < 1e3 * EPS64 * vbound:  # near rounding: refresh the scale of the values
                vmax = vbound = part.absmax(V)
            floor = 64 * EPS64 * vmax
            rho = contraction(since, 2, RATE_SWEEPS // 2, rho_min)
            if rho < 1.0 and residual > floor:
                rho_before = rho
            err = error_estimate(since, lag=2, window=RATE_SWEEPS // 2, rho_min=rho_min, floor=floor,
                                 rho_before=rho_before)
            if ((handover or policy_sweeps or len(since) > RATE_SWEEPS) and math.isnan(rho_before)
                    and residual <= floor and sweeps >= min_sweeps):
                # every change is rounding noise and no rate could be read: after the accelerated
                # phase; when the fixed-policy sweeps between Bellman sweeps leave those at
                # rounding noise from the start (the obstacle hazard table: max|dV| 9e-13 from the
                # fifth Bellman sweep on); or plain sweeps that reached the floor before the rate
                # could be read (the 16 x 12 coarse level of a 31 x 24 waypoint table: 35.6, 26.4,
                # 0.43, then 7.1e-15 for ever, which ran to max_sweeps). Then assume the slowest
                # plain rate this project has measured. (The fixed-policy sweeps' own rate is not
                # read: the code that meant to passed 8 changes to a window of 9 and never read
                # one, so every modified policy iteration table has stopped on this rate; reading
                # it would lower their estimates, which no exact check of a discounted chain here
                # can vouch for.)
                err = 2.0 * residual * ROUNDING_RHO / (1.0 - ROUNDING_RHO)
            if err < tol and sweeps >= min_sweeps:
                break
        elif residual < tol:
            break
        held = hold(policy) if policy_sweeps else None
        for _ in range(policy_sweeps):
            vbound += held(V, forward)
            forward = not forward
        # (a forward+backward pair has just ended; at the rounding floor there is no slow mode
        # left to remove, and a jump on noise would only restart the stopping history)
        if extra is not None and forward and residual > floor:
            count = extra.count
            extra.after_pair(V, policy, residual)
            if extra.count != count:  # a jump, or a jump undone: the history restarts here
                jumped = sweeps
                rho_min = math.sqrt(extra.rho) if extra.count > count else 0.0
                vbound = part.absmax(V)
    seconds = time.perf_counter() - t0
    if stop == "error":
        converged = bool(err < tol and part.all_finite(V))
    else:
        converged = bool(residual < tol and part.all_finite(V))
        rho = _rate(history)
        err = residual * rho / (1 - rho) if 0 < rho < 1 else (0.0 if residual == 0 else math.inf)
    if extra is not None:
        method += f"+extrapolation({extra.count})"
    stats = SolverStats(sweeps, float(residual), seconds, tol, converged, float(err), method, stop=stop)
    shape_t = chain.grid.shape
    pol = policy.reshape(shape_t)
    return Result(V.reshape(shape_t), pol, chain.controls, stats)


# the accelerated phase runs to a change of PHASE_TOL x tol; then plain sweeps under the method's
# own stop take over from there, so the stored error estimate is the plain one, measured over at
# least FINISH_SWEEPS sweeps: right after the phase the fast modes are still dying and a shorter
# window under-reads the contraction (measured on the 24 x 24 x 24 inspection chain at tol 1e-4:
# estimate 0.88 x the actual error after 8 sweeps, 2.3 x after 16; the red role 1.4-1.7 x)
PHASE_TOL = 1e-2
FINISH_SWEEPS = 16
# Bellman sweeps modified policy iteration takes at least before the rounding rule below may stop it
MPI_MIN_SWEEPS = 8
# a plain rate to assume when the accelerated phase has left the changes at rounding level (the
# slowest measured: chapter 7's red role, 50 x 36 x 36, ~0.9999 a sweep)
ROUNDING_RHO = 0.9999
# the changes the stop's rate is read from: four forward-and-backward pairs and the change before
RATE_SWEEPS = 8


def _pair(sweep, V, policy, improve: bool) -> float:
    """A forward then a backward sweep in place; the larger max |dV| (nan wins)."""
    a = sweep(V, policy, improve, True)
    b = sweep(V, policy, improve, False)
    return a if (a > b or a != a) else b


# Policy iteration with BiCGSTAB evaluations (``policy_iteration`` where ``krylov`` is in use). Each
# Bellman pair is followed by the evaluation of the controls it chose, by the Krylov phase
# (krylov.py), to EVAL_FRACTION of the Bellman pair's change: inexact, as the first pairs' controls
# are far from final. Measured from the coarse-grid start as the pipeline runs it (100 x 72 x 72, 2
# threads, to a Bellman change of tol / 100): the inspection value 624 sweeps / 12.7 s against plain
# value iteration's 722 / 26.7 s, chapter 7's red role 1,764 / 33.1 s against 2,489 / 82.5 s
# (fractions 0.01 and 0.3: 632 / 12.0 s and 582 / 11.9 s on inspection). The sweeps of an
# evaluation are the one-policy operator's, about 0.65 of a Bellman sweep's cost.
EVAL_FRACTION = 0.1
# policies in a row whose Bellman pair did not leave a new smallest change before the plain sweeps
# take over (the measured runs set a new smallest change at least every 2 to 3 policies; ties between
# controls could otherwise keep two policies alternating)
POLICY_STALL = 8
# Policy iteration runs only where its target, PHASE_TOL x tol, is at least this many rounding
# units of the values, and hands over once a Bellman pair's change falls below it: the plain
# sweeps that follow must see changes above rounding to read the contraction their error
# estimate needs. Handed over at rounding level, they assume the rate ROUNDING_RHO, whose estimate
# a tolerance that tight never meets (chapter 7's red role at 30 x 24 x 24 and tol 1e-8: 7e-8;
# the obstacle hazard table at tol 1e-8: 3.6e-8, after 200,000 sweeps); value iteration reads
# its rate on the way down.
PI_ROUNDING = 1e3


def _policy_iteration(sweep, V: np.ndarray, policy: np.ndarray, target: float, max_sweeps: int,
                      progress: Progress | None, floor: float = -math.inf,
                      part: Part = WHOLE) -> tuple[int, int, str]:
    """Policy iteration in place until a Bellman pair changes no value by ``target``: a Bellman pair,
    then the BiCGSTAB evaluation of its controls. Stops early (for the plain sweeps to take over)
    on a change that is not finite (cells that never end), near rounding level (PI_ROUNDING: the
    values grow from where they started), after POLICY_STALL policies without a smaller change,
    on an evaluation that gave up (transport, where BiCGSTAB gains too slowly), or on one that
    left a value below ``floor`` (a lower bound of every policy's values, Chain.value_floor): that
    was no evaluation. In the last three cases V and the policy go back to where they started,
    and value iteration runs as it would have without this phase: from the values of inexact
    evaluations it can crawl or worse (chapter 4's noise at 16 x 12 x 12: the second policy's
    values came out 6.6e4 below the solution, and value iteration from there had a change of
    9.9 after 2,000 sweeps, against 95 sweeps from M; chapter 7's blue role at 100 x 72 x 72,
    its start changed by rounding only: the Bellman change fell to 13.7, then rose to ~1,500
    for 8 policies, and value iteration from the values of that smallest change kept changes
    of 2-556 for 6,000 sweeps; the inspection table in one run: a line sweep from there gave a
    value that was not finite, the line of an improper policy being singular).
    An evaluation that gives up right after a Bellman pair that set a new smallest change leaves
    V as that pair left it for the plain sweeps instead ("handed over").
    Returns (sweeps, policies, "" or "gave up" or "handed over")."""
    from . import krylov

    hold = _evaluator(sweep)
    start_V, start_policy = V.copy(), policy.copy()  # to give up to

    def give_up() -> None:
        V[:] = start_V
        policy[:] = start_policy

    sweeps = outer = 0
    best, best_outer = math.inf, 0
    while sweeps + 2 <= max_sweeps:
        r = _pair(sweep, V, policy, True)
        sweeps += 2
        outer += 1
        if progress is not None:
            progress(sweeps, r)
        if not (r >= target) or not math.isfinite(r) or r <= PI_ROUNDING * EPS64 * _scale(V, part):
            return sweeps, outer, ""
        if r < best:
            best, best_outer = r, outer
        elif outer - best_outer >= POLICY_STALL:
            give_up()
            return sweeps, outer, "gave up"
        start = sweeps
        shifted = None if progress is None else (lambda k, res: progress(start + k, res))
        held = hold(policy)  # the controls this Bellman pair chose

        def pair(y: np.ndarray) -> float:
            return max(held(y, True), held(y, False))

        done, iterations, moved, _ = krylov.evaluate(pair, V, max(target, EVAL_FRACTION * r),
                                                  max_sweeps - sweeps, shifted, part)
        sweeps += done
        if moved and _below(V, floor, part):
            give_up()
            return sweeps, outer, "gave up"
        if moved and math.isfinite(floor):
            # rounding in the Krylov sums leaves values of ~0 slightly below the floor (-1.6e-20 on
            # the demo obstacle table, whose probabilities then came out negative); the sweeps
            # keep values above it once they are, so lift them to it
            np.maximum(V, floor, out=V)
        if iterations > 0 and not moved:
            if best_outer == outer:
                # the evaluation failed, but the Bellman pair before it set a new smallest change:
                # V is that pair's, values of policy iteration while it converged, so value iteration
                # takes over from there (chapter 7's red role on its mirror half: an evaluation at a
                # Bellman change of 0.0115 left BiCGSTAB at no smaller change than 0.0085 after 25
                # iterations; value iteration from the start then took 3,015 sweeps / 71 s, from
                # here 1,847 / 38 s, the table within 3.2e-6 of the whole grid's at tol 1e-5)
                return sweeps, outer, "handed over"
            give_up()
            return sweeps, outer, "gave up"
    return sweeps, outer, ""


def _scale(V: np.ndarray, part: Part = WHOLE) -> float:
    """The largest finite |V| (0 if none), over the ranks."""
    return float(part.finite_range(V)[1])


def _below(V: np.ndarray, floor: float, part: Part = WHOLE) -> bool:
    """Whether a finite value of V lies below ``floor`` by more than rounding (on any rank)."""
    if not math.isfinite(floor):
        return False
    low, top = part.finite_range(V)
    return low < floor - 64 * EPS64 * max(1.0, abs(floor), float(top))


def optimal_value(chain: Chain, tol: float, max_sweeps: int, V0=None, policy0: np.ndarray | None = None,
                    policy_sweeps: int = 0, order: str = "auto", extrapolate: bool = False,
                    progress: Progress | None = None, method: str = "gauss-seidel",
                    stop: str = "residual", krylov: bool = False, policy_iteration: bool = False) -> Result:
    """The optimal value and policy of the chain (minimum over its controls): Gauss-Seidel value
    iteration, or policy iteration first where ``policy_iteration`` asks for it.

    ``method``: "gauss-seidel" (point sweeps, the reference), "point" (the same sweeps by the
    specialised kernels of point.py) or "line" (each line of the last axis solved exactly for the
    controls the sweep picks, relax.py). Stops when the error
    estimate (``stop="error"``) or a sweep's max |dV| (``stop="residual"``) is below ``tol``, or
    after ``max_sweeps``. ``policy_sweeps`` > 0 gives modified policy iteration: that many cheaper
    fixed-policy sweeps after each Bellman sweep; ``extrapolate`` removes the slowest error mode
    when it dominates (see aitken.py). ``policy_iteration`` with ``krylov`` (method "line"): policy
    iteration with BiCGSTAB evaluations first (see _policy_iteration), then the plain sweeps and
    stop from its result. ``V0``: initial values of free cells (default 0).
    """
    V = initial_values(chain, V0)
    policy = (np.zeros(chain.grid.size, dtype=np.int8) if policy0 is None
              else np.ascontiguousarray(policy0, dtype=np.int8).ravel().copy())
    name = method + (f"+policy_sweeps({policy_sweeps})" if policy_sweeps else "")
    return _solve(chain, V, policy, True, tol, max_sweeps, policy_sweeps, order, progress, name,
                  extrapolate, method, stop, krylov, policy_iteration)


def _solve(chain: Chain, V, policy, improve: bool, tol: float, max_sweeps: int, policy_sweeps: int,
           order: str, progress: Progress | None, name: str, extrapolate: bool, method: str, stop: str,
           krylov: bool = False, policy_iteration: bool = False) -> Result:
    """The accelerated phase, then the plain sweeps (_run) on the same operator from where it left
    off, at least FINISH_SWEEPS of them, which measure the stored error estimate; the stats count
    both phases. The phase: by the line method when ``krylov``, an evaluation's BiCGSTAB over
    sweep pairs (krylov.py) to a pair change of PHASE_TOL x tol (then no extrapolation: no slow
    mode is left for it; where its stall rules ended it short of that, the plain sweeps
    extrapolate from where it left off, and where it gave up without progress they run from the
    start as without it), or a value solve's policy iteration when ``policy_iteration``
    (_policy_iteration); else the plain sweeps alone."""
    sweep = _sweeper(chain, method, order, policy=None if improve else policy)
    from .krylov import evaluate as krylov_evaluate, in_use, in_value_solves

    t0 = time.perf_counter()
    handover = True
    if not improve and in_use(krylov, method):
        done, cycles, handover, met = krylov_evaluate(lambda y: _pair(sweep, y, policy, False), V,
                                                       PHASE_TOL * tol, max_sweeps, progress, chain.part)
        name += "+krylov" if handover else "+krylov(gave up)"
        # a phase that met its target left no slow mode for the extrapolation (nor room for its
        # copies, docs/engine.md); one that its stall rules ended short of it left them all: chapter
        # 7's red time table at 2-degree steps, 1,829 sweeps / 89 s with them against a change
        # still 5e-4 a sweep after 7,246 sweeps / 390 s without
        extrapolate = extrapolate and not (handover and met)
    elif (improve and in_value_solves(policy_iteration, krylov, method)
            and PHASE_TOL * tol >= PI_ROUNDING * EPS64 * _scale(V, chain.part)):
        done, cycles, status = _policy_iteration(sweep, V, policy, PHASE_TOL * tol, max_sweeps, progress,
                                                  chain.value_floor, chain.part)
        name += "+pi" + (f"({status})" if status else "")
    else:
        return _run(chain, V, policy, improve, tol, max_sweeps, policy_sweeps, order, progress, name,
                    extrapolate, method, stop, sweep)
    shifted = None if progress is None else (lambda k, r: progress(done + k, r))
    res = _run(chain, V, policy, improve, tol, max(max_sweeps - done, 1), policy_sweeps, order, shifted,
               name, extrapolate, method, stop, sweep, handover=handover)
    stats = dataclasses.replace(res.stats, sweeps=res.stats.sweeps + done,
                                seconds=time.perf_counter() - t0, cycles=cycles)
    return Result(res.V, res.policy, res.controls, stats)


def policy_evaluation(chain: Chain, policy: np.ndarray, tol: float, max_sweeps: int, V0=None,
                      order: str = "auto", extrapolate: bool = False,
                      progress: Progress | None = None, method: str = "gauss-seidel",
                      stop: str = "residual", krylov: bool = False) -> Result:
    """Value of a fixed policy (grid-shaped control indices): the backward Kolmogorov equation.
    ``method`` and ``stop`` as in ``optimal_value``; ``krylov`` (method "line"): BiCGSTAB over the
    sweep pairs first (krylov.py), then the plain sweeps."""
    V = initial_values(chain, V0)
    pol = np.ascontiguousarray(policy, dtype=np.int8).ravel().copy()
    name = method + "-policy"
    return _solve(chain, V, pol, False, tol, max_sweeps, 0, order, progress, name, extrapolate, method,
                  stop, krylov)
