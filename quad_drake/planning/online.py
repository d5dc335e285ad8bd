"""Online obstacle avoidance: the map built in flight and the receding-horizon planner
(docs/equations.md §17).

- OccupancyMapper: integrates each RangeSensor scan into an OccupancyMap (abstract state),
  half a scan period after the scan (its processing latency).
- RecedingHorizonPlanner: every 1/rate s, from the current reference state (position,
  velocity, acceleration, jerk of the trajectory it handed over last), it

  1. searches the map's ``traversable`` grid (every guide_stride-th cell) from the
     reference position's cell to the goal's with the project's A*
     (quad_drake.planning.astar.grid_astar, 26-connected, weighted): unknown space counts
     as free, at a surcharge (the goal lies beyond the sensor's range, so the search must
     cross the unknown, but of two ways it prefers the one already seen), and so does the
     space within guide_clearance of the inflated obstacles (the guide keeps to the middle
     of gaps); climbing costs vertical_weight times more;
  2. takes as local goal the farthest cell of that path, within ``horizon`` of the
     reference position, that a straight segment reaches through *safe* cells (every
     cell within the inflation known free; the paper's line-of-sight condensing on the
     map instead of the world);
  3. joins the reference state to rest at that local goal with a RestSegment
     (continuous up to jerk), and hands it over if every point of it is safe; otherwise
     it tries nearer points of the path.

  Every trajectory it hands over lies wholly in known-free space and ends at rest there:
  it is its own stopping trajectory (FASTER's back-up, Tordesillas et al. 2021). When no
  candidate is safe the previous one goes on, and brings the vehicle to rest in known
  free space: the vehicle stops and hovers until a safe plan exists.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from quad_drake.planning.astar import grid_astar
from quad_drake.planning.dijkstra import NoPathError
from quad_drake.planning.occupancy import (
    UNKNOWN,
    OccupancyMap,
    SafetyArgs,
    points_safe,
    segment_safe,
)
from quad_drake.planning.online_config import OnlinePlannerConfig
from quad_drake.trajectory.continuation import RestSegment, allocate_rest_segment

__all__ = [
    "OnlinePlannerConfig",
    "OccupancyMapper",
    "RecedingHorizonPlanner",
    "Replan",
    "PlannerState",
    "OnlineFlight",
    "map_inflation",
    "executed_reference",
]


def map_inflation(inflation: float, resolution: float) -> float:
    """The map's inflation [m]: the planner's (vehicle radius + safety margin) plus half a
    cell's diagonal, since a point may lie anywhere in its cell."""
    return float(inflation) + 0.5 * math.sqrt(3.0) * float(resolution)


class OccupancyMapper(LeafSystem):
    """The occupancy map, updated from every scan.

    .. pydrake_system::

        name: OccupancyMapper
        input_ports:
        - scan
        output_ports:
        - map

    - scan (3 + 4 N): RangeSensor's output.
    - map (abstract): the OccupancyMap.

    Abstract state: the OccupancyMap, which starts with every cell unknown except the
    inflation ball round ``start`` (the take-off spot is known clear: the scenario
    requires it); a periodic update every ``period`` s, ``offset`` s after each scan,
    integrates the latest scan.
    """

    def __init__(
        self,
        bounds,
        resolution: float,
        inflation: float,
        num_rays: int,
        period: float,
        start,
        *,
        min_obstacle_size: float = 0.3,
        guide_clearance: float = 0.0,
        offset: float | None = None,
    ):
        LeafSystem.__init__(self)
        initial = OccupancyMap(
            bounds.min,
            bounds.max,
            resolution,
            inflation,
            min_obstacle_size,
            inflation + guide_clearance if guide_clearance > 0 else 0.0,
        )
        _warm_up()
        initial.clear_ball(start)
        self.num_rays = int(num_rays)
        self.scan_input_port = self.DeclareVectorInputPort("scan", 3 + 4 * self.num_rays)
        self._map = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            period, 0.5 * period if offset is None else offset, self._integrate
        )
        self.map_output_port = self.DeclareStateOutputPort("map", self._map)

    def occupancy(self, context) -> OccupancyMap:
        """The OccupancyMap in this system's ``context``."""
        return context.get_abstract_state(int(self._map)).get_value()

    def _integrate(self, context, state):
        scan = self.scan_input_port.Eval(context)
        # ``state`` is Drake's copy of the context's state (OccupancyMap.__deepcopy__): the
        # scan goes into it, the context's map is left as it was.
        state.get_mutable_abstract_state(int(self._map)).get_mutable_value().integrate(
            scan[:3], scan[3:].reshape(self.num_rays, 4)
        )


@dataclass(frozen=True)
class Replan:
    """One replan: when [s], how long it computed [s] (wall clock), what it handed over."""

    time: float  # s, simulated time of the replan
    wall_time: float  # s, the computation (search, local goal, trajectory, checks)
    outcome: str  # "new" (a trajectory handed over), "kept" (no safe one), "arrived"
    segment: RestSegment | None  # the trajectory handed over, when "new"
    guide: np.ndarray | None = None  # (K, 3) m, the search's path through the map


@dataclass(frozen=True)
class PlannerState:
    """The planner's abstract state: the trajectory in effect and every replan so far."""

    active: RestSegment
    replans: tuple = ()
    # Guide cells (stride grid) closed to the search: where it stood still, blocked.
    blocked: tuple = ()
    # The trajectories in effect, (start time [s], segment): the flown reference.
    history: tuple = field(default=())

    def __deepcopy__(self, memo):
        return self  # immutable


#: The most recent blocked guide cells the search avoids (older ones lapse), and how near
#: the vehicle (guide cells, Chebyshev) none is.
MAX_BLOCKED, BLOCK_REACH = 20, 2


@njit(cache=True, nogil=True)
def _farthest_visible(
    logodds,
    ball,
    origin,
    resolution,
    size,
    memo,
    pocket_memo,
    start,
    path,
    limit,
    count,
    out,
    escape,
):
    """Indices (into ``out``, at most ``count``) of the points of ``path`` (from the far end,
    within ``limit`` [m] of ``start``) that a safe straight segment from ``start`` reaches,
    farthest first; returns how many were found."""
    found = 0
    for i in range(path.shape[0] - 1, 0, -1):
        d = 0.0
        for j in range(3):
            d += (path[i, j] - start[j]) ** 2
        if d > limit * limit:
            continue
        if segment_safe(
            logodds, ball, origin, resolution, size, memo, pocket_memo, start, path[i], escape
        ):
            out[found] = i
            found += 1
            if found == count:
                break
    return found


class RecedingHorizonPlanner(LeafSystem):
    """Replans toward ``goal`` on the map every 1/config.rate s (see the module docstring).

    .. pydrake_system::

        name: RecedingHorizonPlanner
        input_ports:
        - map
        output_ports:
        - trajectory

    - map (abstract): OccupancyMapper's OccupancyMap.
    - trajectory (abstract): the RestSegment in effect (PlannedTrajectorySource plays it).

    Abstract state: a PlannerState (the segment in effect, the replans, the segments'
    history), starting at rest at ``start``. A periodic update every 1/rate s (the first
    at t = 0) replans.
    """

    def __init__(
        self,
        config: OnlinePlannerConfig,
        start,
        goal,
        *,
        average_speed: float,
        max_acceleration: float,
        horizon: float,
    ):
        LeafSystem.__init__(self)
        self.config = config.validate()
        self.goal = np.asarray(goal, dtype=float)
        self.average_speed = float(average_speed)
        self.max_acceleration = float(max_acceleration)
        self.horizon = float(horizon)
        hover = RestSegment.hover(0.0, np.asarray(start, float))
        self.map_input_port = self.DeclareAbstractInputPort("map", AbstractValue.Make(None))
        self._state = self.DeclareAbstractState(
            AbstractValue.Make(PlannerState(active=hover, history=((0.0, hover),)))
        )
        self.DeclarePeriodicUnrestrictedUpdateEvent(1.0 / config.rate, 0.0, self._replan)
        self.trajectory_output_port = self.DeclareAbstractOutputPort(
            "trajectory",
            lambda: AbstractValue.Make(hover),
            self._calc_trajectory,
            prerequisites_of_calc={self.all_state_ticket()},
        )

    def planner_state(self, context) -> PlannerState:
        """The PlannerState in this system's ``context``."""
        return context.get_abstract_state(int(self._state)).get_value()

    def _calc_trajectory(self, context, output):
        output.set_value(self.planner_state(context).active)

    def _replan(self, context, state) -> None:
        start_wall = time.perf_counter()
        t = context.get_time()
        current = self.planner_state(context)
        occupancy: OccupancyMap = self.map_input_port.Eval(context)
        outcome, segment, guide, block = self.plan(occupancy, current.active, t, current.blocked)
        wall = time.perf_counter() - start_wall
        history = current.history + ((t, segment),) if segment is not None else current.history
        record = Replan(time=t, wall_time=wall, outcome=outcome, segment=segment, guide=guide)
        state.get_mutable_abstract_state(int(self._state)).set_value(
            PlannerState(
                active=segment if segment is not None else current.active,
                replans=current.replans + (record,),
                history=history,
                blocked=current.blocked + ((block,) if block is not None else ()),
            )
        )

    def plan(self, occupancy: OccupancyMap, active: RestSegment, t: float, blocked: tuple = ()):
        """(outcome, new segment or None, guide path or None, guide cell to block or None)
        at time t [s].

        A vehicle at rest whose guide leads nowhere safe would wait there for good (its
        scans no longer change): the guide's first point beyond the safe part is then
        closed to later searches, which look for another way.
        """
        if np.linalg.norm(active.end_point - self.goal) < 1e-9 and self._still_safe(
            occupancy, active, t
        ):
            return "arrived", None, None, None  # the trajectory in effect ends at the goal
        state = active.derivatives(t, order=3)
        guide = self._guide(occupancy, state[0], blocked)
        if guide is None:
            return "kept", None, None, None
        args = occupancy.safety_args()
        # New hits can leave the vehicle's own spot unsafe (a surface seen closer than it
        # was): the first inflation's length of the way out is then not asked to be safe.
        escape = 0.0 if points_safe(*args, state[:1]).all() else occupancy.inflation
        picks = np.empty(self.config.candidates, np.int64)
        found = _farthest_visible(
            *args,
            np.ascontiguousarray(state[0]),
            guide,
            self.horizon,
            self.config.candidates,
            picks,
            escape,
        )
        for i in picks[:found]:
            end = guide[i]
            if np.linalg.norm(end - state[0]) < 0.5 * occupancy.resolution:
                break  # no progress left on this path
            segment = allocate_rest_segment(
                t,
                state,
                end,
                average_speed=self.average_speed,
                max_acceleration=self.max_acceleration,
            )
            if self._segment_safe(occupancy, segment, t, args, escape):
                return "new", segment, guide, None
        block = None
        if t >= active.end_time:  # at rest, and no way on along this guide
            step = occupancy.resolution * self.config.guide_stride
            cells = np.rint((guide - occupancy.origin) / step).astype(np.int64)
            # The guide's first cell beyond the safe part that is not next to the vehicle
            # (_guide never closes the vehicle's own surroundings).
            away = np.max(np.abs(cells - cells[0]), axis=1) > BLOCK_REACH
            away[: picks[0] + 1 if found else 1] = False
            if away.any():
                block = tuple(int(v) for v in cells[int(np.argmax(away))])
        return "kept", None, guide, block

    def _guide(self, occupancy: OccupancyMap, position, blocked=()) -> np.ndarray | None:
        """The A* path (K, 3) [m] from ``position`` to the goal on the traversable grid
        (every guide_stride-th cell), starting at ``position`` and ending at the goal; None
        without one."""
        stride = self.config.guide_stride
        # Every stride-th cell: a passage a single map cell wide may be missed (the guide
        # goes round), never invented.
        free = occupancy.occupied_near[::stride, ::stride, ::stride] == 0  # traversable
        # Dear: unknown, or within guide_clearance of the inflated obstacles, so the guide
        # keeps to the middle of a gap, where the local goals can be safe.
        dear = (occupancy.logodds[::stride, ::stride, ::stride] == UNKNOWN) | (
            occupancy.occupied_wide[::stride, ::stride, ::stride] > 0
        )
        step = occupancy.resolution * stride

        def cell(p):
            return np.rint((np.asarray(p, float) - occupancy.origin) / step).astype(np.int64)

        here = cell(position)
        for cell_index in blocked[-MAX_BLOCKED:]:
            # Never round the vehicle itself: it would shut it in.
            if np.max(np.abs(np.asarray(cell_index) - here)) <= BLOCK_REACH:
                continue
            lo = np.maximum(np.asarray(cell_index) - 1, 0)
            free[
                lo[0] : cell_index[0] + 2, lo[1] : cell_index[1] + 2, lo[2] : cell_index[2] + 2
            ] = False
        start = _nearest_free(free, cell(position))
        goal = _nearest_free(free, cell(self.goal), reach=1)
        if start is None or goal is None:
            return None
        try:
            _, cells = grid_astar(
                free,
                start,
                goal,
                connectivity=26,
                resolution=step,
                dear=dear,
                surcharge=self.config.unknown_surcharge,
                heuristic_weight=self.config.guide_heuristic_weight,
                vertical_weight=self.config.vertical_weight,
            )
        except NoPathError:
            return None
        path = occupancy.origin + step * cells.astype(float)
        path[-1] = self.goal
        return np.ascontiguousarray(
            np.vstack([position, path[1:]]) if len(path) > 1 else np.vstack([position, self.goal])
        )

    def _segment_safe(
        self,
        occupancy: OccupancyMap,
        segment: RestSegment,
        t: float,
        args: SafetyArgs,
        escape: float = 0.0,
    ) -> bool:
        """Every point of the segment from t on, sampled at most a quarter cell apart,
        but the ones within ``escape`` [m] of its start."""
        speed = segment.max_norms()[0]
        span = max(segment.end_time - t, 0.0)
        n = max(2, int(math.ceil(4.0 * speed * span / occupancy.resolution)) + 1)
        points = segment.sample(np.linspace(t, t + span, n))
        safe = points_safe(*args, points)
        if escape > 0:
            safe |= np.linalg.norm(points - points[0], axis=1) < escape
        return bool(np.all(safe))

    def _still_safe(self, occupancy: OccupancyMap, segment: RestSegment, t: float) -> bool:
        return self._segment_safe(occupancy, segment, t, occupancy.safety_args())


def _warm_up() -> None:
    """Compiles (or loads) the mapping and planning kernels on a tiny map, before a
    simulation starts: a first compile inside it would stall the integrator's watchdog."""
    tiny = OccupancyMap([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], 0.25, 0.3)
    tiny.integrate([0.5, 0.5, 0.5], np.array([[0.9, 0.5, 0.5, 1.0], [0.1, 0.5, 0.5, 0.0]]))
    path = np.array([[0.5, 0.5, 0.5], [0.75, 0.5, 0.5]])
    _farthest_visible(*tiny.safety_args(), path[0], path, 1.0, 1, np.empty(1, np.int64), 0.0)
    free = np.ones((2, 2, 2), bool)
    grid_astar(
        free,
        (0, 0, 0),
        (1, 1, 1),
        connectivity=26,
        dear=free,
        surcharge=1.0,
        heuristic_weight=2.0,
        vertical_weight=2.0,
    )


def _inside(grid: np.ndarray, index) -> bool:
    return bool(np.all(np.asarray(index) >= 0) and np.all(np.asarray(index) < grid.shape))


def _nearest_free(free: np.ndarray, index, reach: int = 3):
    """``index`` if it is a free cell of ``free``, else the nearest free one within
    ``reach`` cells (Chebyshev), else None."""
    index = np.asarray(index, dtype=np.int64)
    if _inside(free, index) and free[tuple(index)]:
        return index
    best, best_d = None, math.inf
    r = np.arange(-reach, reach + 1)
    for offset in np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3):
        c = index + offset
        d = float(offset @ offset)
        if d < best_d and _inside(free, c) and free[tuple(c)]:
            best, best_d = c, d
    return best


def executed_reference(history, end: float):
    """The reference the trajectory source played: each (start time [s], RestSegment) of
    ``history`` from its start time to the next one's, the last until ``end`` [s]; a
    Drake PiecewisePolynomial (3 rows, m) whose pieces are exact (degree 7, or constant
    where a segment had come to rest)."""
    from pydrake.polynomial import Polynomial
    from pydrake.trajectories import PiecewisePolynomial

    pieces, breaks = [], []
    times = [t for t, _ in history] + [max(end, history[-1][0])]
    for (t_start, segment), t_next in zip(history, times[1:]):
        if t_next <= t_start:
            continue
        rest = min(max(segment.end_time, t_start), t_next)
        if rest > t_start:  # moving: the polynomial re-expanded about t_start
            shift = t_start - segment.t0
            c = segment.coefficients
            coefficients = np.array([_shifted(c[i], shift) for i in range(3)])
            pieces.append(np.array([[Polynomial(coefficients[i])] for i in range(3)]))
            breaks.append(t_start)
        if t_next > rest:
            p = segment.derivatives(rest, order=0)[0]
            pieces.append(np.array([[Polynomial([float(v)])] for v in p]))
            breaks.append(rest)
    breaks.append(times[-1])
    return PiecewisePolynomial(pieces, breaks)


def _shifted(c: np.ndarray, shift: float) -> np.ndarray:
    """Coefficients of p(tau + shift) for p with power coefficients c."""
    out = np.zeros_like(c)
    for n, cn in enumerate(c):
        for k in range(n + 1):
            out[k] += cn * math.comb(n, k) * shift ** (n - k)
    return out


@dataclass
class OnlineFlight:
    """An online mission's plan and trajectory, read from the planner after the flight.

    The fields FlightResult's plan and trajectory have: ``position`` (the executed
    reference), ``total_duration`` [s] (the arrival: when the last trajectory came to rest
    at the goal; the simulated time when it never did), ``waypoints`` (the start and every
    local goal handed over, (K, 3) m) and ``planning_time_s`` (every replan's computation).
    """

    replans: tuple  # every Replan
    history: tuple  # (start time [s], RestSegment) of every trajectory in effect
    arrived: bool  # the last trajectory came to rest at the goal
    total_duration: float  # s
    position: object  # PiecewisePolynomial [m]
    known_map_flight_time_s: float | None  # s, the known-map plan's (None: it has no path)
    scans: int = 0
    occupied_cells: int = 0
    known_cells: int = 0
    occupied_points: np.ndarray | None = None  # (K, 3) m, the final map's occupied cells

    @property
    def breaks(self) -> list[float]:
        """The replans that handed a trajectory over, then the arrival [s]."""
        return [t for t, _ in self.history] + [self.total_duration]

    def trajectory_samples(self, count: int = 30) -> list[np.ndarray]:
        """Each handed-over trajectory from its hand-over to its rest, (count, 3) m."""
        return [
            seg.sample(np.linspace(t, max(seg.end_time, t), count)) for t, seg in self.history[1:]
        ]

    @property
    def waypoints(self) -> np.ndarray:
        return np.array(
            [self.history[0][1].end_point] + [s.end_point for _, s in self.history[1:]]
        ).reshape(-1, 3)

    @property
    def raw_path(self) -> np.ndarray:
        return self.waypoints

    @property
    def planning_time_s(self) -> float:
        return float(sum(r.wall_time for r in self.replans))

    def replan_times(self) -> np.ndarray:
        """Wall time [s] of every replan that searched (not the ones after arrival)."""
        return np.array([r.wall_time for r in self.replans if r.outcome != "arrived"])

    def to_dict(self) -> dict:
        times = self.replan_times()
        stats = (
            {
                "p50": float(np.percentile(times, 50)),
                "p99": float(np.percentile(times, 99)),
                "max": float(times.max()),
            }
            if len(times)
            else {"p50": None, "p99": None, "max": None}
        )
        known = self.known_map_flight_time_s
        return {
            "replans": len(times),
            "trajectories_handed_over": sum(r.outcome == "new" for r in self.replans),
            "replans_without_safe_trajectory": sum(r.outcome == "kept" for r in self.replans),
            "replan_time_s": stats,
            "reached_goal": self.arrived,
            "known_map_flight_time_s": known,
            "flight_time_ratio": (self.total_duration / known if self.arrived and known else None),
            "scans": self.scans,
            "occupied_cells": self.occupied_cells,
            "known_cells": self.known_cells,
        }
