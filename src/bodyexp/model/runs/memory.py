"""What a run needs in memory, and what the machine can give it: a run is refused before
it allocates, naming the setting that decides the size, rather than killed mid-way."""

from __future__ import annotations

import os

from ..config import Settings, SettingsError
from ..loop.spaces import n_actions, n_states, n_tables
from ..records import N_TRAJ, rec_float, rec_int


def memory_needed(settings: Settings, trajectory: bool = False,
                  robots: int = 2) -> dict[str, int]:  # fmt: skip
    """Bytes a run of ``settings`` with ``robots`` robots allocates, by the setting that
    decides them."""
    s = settings
    need = {
        "run.trials": s.run.trials * (len(rec_int(robots)) + len(rec_float(robots))) * 8,
        "run.evaluation_trials": (
            s.run.evaluation_trials * (len(rec_int(robots)) + len(rec_float(robots))) * 8
        ),
        "sensing.*_sectors": n_tables(s, robots) * n_states(s) * n_actions(s) * 8,
    }
    if trajectory:
        need["run.max_steps"] = (s.run.max_steps + 1) * robots * N_TRAJ * 8
    return need


def _read_int(path: str) -> int | None:
    try:
        with open(path) as f:
            text = f.read(64).strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _cgroup_room() -> int | None:
    """Bytes this process's memory cgroup (v2, else v1) still allows, if it is limited."""
    try:
        with open("/proc/self/cgroup") as f:
            lines = f.read(65536).splitlines()
    except OSError:
        return None
    rooms = []
    for line in lines:
        hier, _, rest = line.partition(":")
        controllers, _, path = rest.partition(":")
        if hier == "0" and controllers == "":  # v2
            base = f"/sys/fs/cgroup{path.rstrip('/')}"
            limit, used = _read_int(f"{base}/memory.max"), _read_int(f"{base}/memory.current")
        elif "memory" in controllers.split(","):  # v1
            for base in (f"/sys/fs/cgroup/memory{path.rstrip('/')}", "/sys/fs/cgroup/memory"):
                limit = _read_int(f"{base}/memory.limit_in_bytes")
                used = _read_int(f"{base}/memory.usage_in_bytes")
                if limit is not None:
                    break
        else:
            continue
        if limit is not None and limit < 1 << 60:
            rooms.append(max(0, limit - (used or 0)))
    return min(rooms) if rooms else None


def _rlimit_room() -> int | None:
    """Bytes the process's own limits (``ulimit -v``, ``ulimit -d``) still allow."""
    import resource

    rooms = []
    for which, field in ((resource.RLIMIT_AS, "VmSize"), (resource.RLIMIT_DATA, "VmData")):
        soft = resource.getrlimit(which)[0]
        if soft == resource.RLIM_INFINITY or soft < 0:
            continue
        used = 0
        try:
            with open("/proc/self/status") as f:
                for line in f:
                    if line.startswith(f"{field}:"):
                        used = int(line.split()[1]) * 1024
        except OSError:
            pass
        rooms.append(max(0, soft - used))
    return min(rooms) if rooms else None


def available_memory() -> int:
    """Bytes of memory this process can still allocate: the machine's available memory
    (MemAvailable, or the physical size), and no more than its memory cgroup and its
    own resource limits (``ulimit -v`` / ``-d``) allow."""
    have = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    have = int(line.split()[1]) * 1024
                    break
    except OSError:
        pass
    if have is None:
        try:
            have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):  # pragma: no cover
            have = 1 << 62
    for room in (_cgroup_room(), _rlimit_room()):
        if room is not None:
            have = min(have, room)
    return have


def check_memory(settings: Settings, trajectory: bool = False, robots: int = 2) -> None:
    """Refuse, before allocating, a run whose arrays cannot fit in this machine's memory."""
    need = memory_needed(settings, trajectory, robots)
    have = available_memory()
    if sum(need.values()) > have:
        key, most = max(need.items(), key=lambda kv: kv[1])
        what = {
            "run.trials": f"run.trials = {settings.run.trials}: the per-trial records",
            "run.evaluation_trials": f"run.evaluation_trials = "
            f"{settings.run.evaluation_trials}: the evaluation's records",
            "sensing.*_sectors": f"the state space ({n_states(settings)} states): the Q-tables",
            "run.max_steps": f"run.max_steps = {settings.run.max_steps}: the trajectory",
        }[key]
        raise SettingsError(
            f"{what} need {most / 2**30:.3g} GiB, more than the {have / 2**30:.3g} GiB of memory "
            "available; use a smaller value"
        )
