"""A classical baseline: ORCA (optimal reciprocal collision avoidance) driving the robots in
bodyexp's own worlds, through the RVO2 binding ``pyrvo`` (extra ``bodyexp[orca]``).

ORCA does not learn: a run is one trial. Each robot is a disc of ``robot.diameter`` (plus
``orca.margin`` for ORCA's own planning), at most ``robot.speed_max`` fast (it may slow to
a stop: ORCA yields by slowing, so ``robot.speed_min`` does not apply), moving in any
direction (omni-directional, as the paper's robots), one ORCA step per cycle
``robot.dt``: ORCA chooses each robot's velocity, bodyexp clips it to the speed limit
(ORCA computes in single precision) and moves the robot, in double precision. Its
preferred velocity points at its goal at full speed (no faster than reaches the goal
within the cycle), plus a small random perturbation drawn from the run's seed
(``orca.perturbation``; the RVO2 examples use one to break perfect symmetry, which
otherwise deadlocks two robots face to face). Walls are ORCA line obstacles.

Outcomes are decided by bodyexp's own tests, not ORCA's: a collision is two centres
closer than a diameter, or a centre closer than a radius to a wall; a robot within
``sensing.goal_tolerance`` of its goal stops there and stays an obstacle; the trial ends
when every robot is at its goal, at the first collision, or at ``run.max_steps``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..config import Settings
from ..records import N_TRAJ, T_HEAD, T_SPEED, T_X, T_Y, rec_float, rec_int
from ..words import GOAL, N_MOVES, ROBOT_COLLISION, TIMEOUT, WALL_COLLISION
from ..world.geometry import distance, wall_distance
from ..world.world import World
from .base import Learner
from .results import Records, RunResult, trajectory_table

#: The extra that installs the binding, and the command that installs it.
EXTRA = "orca"


def orca_available() -> bool:
    try:
        import pyrvo  # noqa: F401
    except ImportError:
        return False
    return True


def missing() -> str:
    return (f"case ORCA needs the ORCA binding pyrvo: install it with "
            f"pip install 'bodyexp[{EXTRA}]'")  # fmt: skip


def play(settings: Settings, seed: int, world: World | None = None):
    """One ORCA trial: (outcome, steps, per-robot reached flags, trajectory rows)."""
    try:
        import pyrvo
    except ImportError:
        raise ImportError(missing()) from None

    s = settings
    w = world if world is not None else s.build_world()
    o = s.orca
    n = w.robots
    radius = s.robot.diameter / 2
    vmax = s.robot.speed_max
    dt = s.robot.dt
    rng = np.random.default_rng(seed)
    sim = pyrvo.RVOSimulator(dt, o.neighbor_distance, o.max_neighbors, o.time_horizon,
                             o.time_horizon_obstacles, radius + o.margin, vmax)  # fmt: skip
    for i in range(n):
        sim.add_agent((float(w.starts[i, 0]), float(w.starts[i, 1])))
    for seg in w.segments:
        sim.add_obstacle([(float(seg[0]), float(seg[1])), (float(seg[2]), float(seg[3]))])
    sim.process_obstacles()
    active = np.ones(n, dtype=bool)
    pos = w.starts.astype(float).copy()
    vel = np.zeros((n, 2))
    rows = [_row(pos, vel, w, n)]
    outcome = TIMEOUT
    steps = 0
    for t in range(s.run.max_steps):
        for i in range(n):
            if not active[i]:
                sim.set_agent_pref_velocity(i, (0.0, 0.0))
                continue
            dx, dy = w.goals[i, 0] - pos[i, 0], w.goals[i, 1] - pos[i, 1]
            d = math.hypot(dx, dy)
            k = min(vmax, d / dt) / d if d > 0 else 0.0
            a = rng.uniform(0.0, 2 * math.pi)
            r = o.perturbation * rng.uniform(0.0, 1.0)
            sim.set_agent_pref_velocity(i, (dx * k + r * math.cos(a), dy * k + r * math.sin(a)))
        sim.do_step()
        steps = t + 1
        for i in range(n):  # ORCA chooses the velocities; bodyexp moves the robots
            if active[i]:
                v = sim.get_agent_velocity(i)
                vx, vy = v.x, v.y
                speed = math.hypot(vx, vy)
                if speed > vmax:  # ORCA computes in single precision
                    vx, vy = vx * vmax / speed, vy * vmax / speed
                pos[i] = (pos[i, 0] + vx * dt, pos[i, 1] + vy * dt)
                vel[i] = (vx, vy)
                sim.set_agent_position(i, (float(pos[i, 0]), float(pos[i, 1])))
                sim.set_agent_velocity(i, (float(vx), float(vy)))
        rows.append(_row(pos, vel, w, n))
        # bodyexp's own tests, with the kernel's distance
        hit = any(distance(pos[a, 0], pos[a, 1], pos[b, 0], pos[b, 1]) < s.robot.diameter
                  for a in range(n) for b in range(a + 1, n))  # fmt: skip
        if hit:
            outcome = ROBOT_COLLISION
            break
        if any(active[i] and wall_distance(pos[i, 0], pos[i, 1], w.segments) < radius
               for i in range(n)):  # fmt: skip
            outcome = WALL_COLLISION
            break
        for i in range(n):
            dg = distance(pos[i, 0], pos[i, 1], w.goals[i, 0], w.goals[i, 1])
            if active[i] and dg <= s.sensing.goal_tolerance:
                active[i] = False  # stops where it is and stays an obstacle
                sim.set_agent_max_speed(i, 0.0)
                sim.set_agent_velocity(i, (0.0, 0.0))
                vel[i] = 0.0
        if not active.any():
            outcome = GOAL
            break
    return outcome, steps, ~active, np.array(rows)


def _row(pos, vel, w, n) -> np.ndarray:
    row = np.full(n * N_TRAJ, -1.0)
    for i in range(n):
        o = i * N_TRAJ
        row[o + T_X], row[o + T_Y] = pos[i]
        speed = math.hypot(*vel[i])
        row[o + T_SPEED] = speed
        heading = math.degrees(math.atan2(vel[i, 1], vel[i, 0])) if speed > 0 else w.headings[i]
        row[o + T_HEAD] = round(heading / 45.0) % 8
    return row


def run_orca(settings: Settings, seed: int, *, trajectory_of: int | None = None,
             world: World | None = None):  # fmt: skip
    """An ORCA run (one trial) as a :class:`bodyexp.model.runs.run.RunResult`: converged when
    every robot reached its goal (trials to convergence 1, steps = the trial's length)."""
    t0 = time.perf_counter()
    outcome, steps, reached, traj = play(settings, seed, world)
    n = traj.shape[1] // N_TRAJ
    cols = {name: np.zeros(1, dtype=np.int64) for name in rec_int(n)}
    cols["outcome"][0] = outcome
    cols["steps"][0] = steps
    for i in range(n):
        cols[f"reached_{i}"][0] = int(reached[i])
    cols.update({name: np.zeros(1) for name in rec_float(n)})
    goal = outcome == GOAL
    result = RunResult(settings, int(seed), Records(cols), 1 if goal else None,
                       float(steps) if goal else None, np.zeros((0, 0, 0)),
                       time.perf_counter() - t0, np.zeros((N_MOVES, 3), np.int64))  # fmt: skip
    if trajectory_of is not None:
        result.trajectory = trajectory_table(traj, n)  # type: ignore[attr-defined]
    return result


def run_orca_model(model, seed: int, rng, trajectory_of: int | None, progress):
    """The learner interface's ``run``: one ORCA trial in the model's world."""
    return run_orca(model.settings, seed, trajectory_of=trajectory_of, world=model.world)


LEARNER = Learner(
    name="orca",
    run=run_orca_model,
)
