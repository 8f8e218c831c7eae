"""The memory a run will need at its peak, estimated at set-up, against what the machine has.

A run that does not fit is refused before its first step (``check``), with one line, instead of
being killed part way. The estimate is the process's resident size once the particles are built
(interpreter, libraries, particle arrays), a fixed allowance for the compiled kernels loaded on
the first step, plus what stepping adds:

- per particle: the force and torque buffers (one set per thread), the rebuild reference, the
  neighbour build's cell arrays, and the copies a frame write makes;
- per listed pair and wall entry: indices and history, twice over while a rebuild carries
  history from the old lists to the new, their id keys, and with a film the film's list of
  entries near its band; as many pairs as a dense packing has neighbours within a mean pair's
  list range, and a wall entry per particle;
- per fluid cell: its fields and the pressure system with its sparse LU factors.

``tests/test_faults.py`` checks the estimate against the measured peak of a run.
"""

from __future__ import annotations

import math
import os
import resource
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

#: Volume fraction of a dense random packing, which bounds the neighbours of a particle.
DENSE_FRACTION = {2: 0.84, 3: 0.64}
#: Neighbours near contact in a dense random packing over those of a uniform one at the same
#: fraction: 6 contacts where the uniform density puts 4.1 centres within two radii (3D).
FIRST_SHELL = 1.5
#: What the first step adds whatever the size: the compiled kernels loaded from the cache,
#: the writers' buffers (measured: about 6 MB at 200 and at 2,000 grains) [bytes].
RUNTIME_BYTES = 16 * 2**20
#: Bytes per fluid cell: a dozen fields and the pressure system's matrix and LU factors
#: (a fill of about 10 per row for the coarse grids lubdem couples to).
FLUID_CELL_BYTES = 2048


@dataclass(frozen=True)
class MemoryEstimate:
    """Peak memory of a run [bytes], by what holds it."""

    process: int  # resident now: interpreter, libraries, built particles, plus RUNTIME_BYTES
    particles: int  # per-particle buffers stepping adds
    pair_lists: int  # neighbour and contact lists with their history
    fluid_grid: int
    outputs: int  # copies made while a frame is written

    @property
    def added(self) -> int:
        return self.particles + self.pair_lists + self.fluid_grid + self.outputs

    @property
    def total(self) -> int:
        return self.process + self.added

    def describe(self) -> str:
        return ", ".join(f"{f.name.replace('_', ' ')} {_gib(getattr(self, f.name))}"
                         for f in fields(self))


def _gib(nbytes: float) -> str:
    return f"{nbytes / 2**30:.2f} GiB"


def resident_bytes() -> int:
    """This process's resident set size now (Linux), else its peak so far."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def listed_pairs(n: int, dim: int, radius: np.ndarray, range_: float) -> int:
    """Pair-list rows a run of ``n`` particles may come to fill: the neighbours each centre has
    within a mean pair's list range (two mean radii plus ``range_`` [m], the interaction range
    and skin) in a dense packing, counted once per pair. (The list's capacity may be larger:
    rows never filled stay untouched zero pages, which take no memory.)"""
    r = np.asarray(radius, float)
    if n == 0:
        return 0
    uniform = DENSE_FRACTION[dim] * (2 * np.mean(r) + range_) ** dim / np.mean(r**dim)
    return math.ceil(0.5 * n * FIRST_SHELL * uniform)


def estimate(system, state) -> MemoryEstimate:
    """The peak memory of stepping ``state`` on ``system`` (built, before the first step)."""
    from lubdem.contact import registry
    from lubdem.contact.generate import layout
    from lubdem.coupling import GridFluid

    p = state.particles
    n, dim = p.n, system.dim
    chunks = max(1, system.threads)
    per_particle = (2 * chunks * 3 * 8  # force and torque buffers
                    + dim * 8  # rebuild reference
                    + 6 * 8)  # cell coordinates, order and members of the neighbour build
    range_ = system.tables.max_gap_range + system.skin
    used = [registry.models()[k] for k in np.unique(system.tables.model)]
    hist = layout(used).hist_size  # history slots per entry of the models in use
    film_list = 8 if system.has_film else 0  # the film's list of entries near its band
    per_entry = 2 * (2 * 4 + hist * 8) + film_list + 2 * 8  # old and new lists, id keys
    entries = listed_pairs(n, dim, p.radius, range_) + n  # pairs, then wall entries
    cells = sum(math.prod(f.grid.shape) for f in system.providers if isinstance(f, GridFluid))
    frame = sum(np.asarray(a).nbytes for a in (p.id, p.type, p.radius, p.x, p.v, p.omega,
                                               p.force))
    return MemoryEstimate(process=resident_bytes() + RUNTIME_BYTES, particles=n * per_particle,
                          pair_lists=entries * per_entry, fluid_grid=cells * FLUID_CELL_BYTES,
                          outputs=3 * frame)


def _read_int(path: str) -> int | None:
    try:
        text = Path(path).read_text().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def available_bytes() -> int | None:
    """Memory this process may still take [bytes]: the system's available memory, or less
    where a control group limits it; None where neither can be read."""
    found = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                found.append(int(line.split()[1]) * 1024)
    except (OSError, ValueError):
        pass
    for limit, usage in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                         ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                          "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        cap, used = _read_int(limit), _read_int(usage)
        if cap is not None and used is not None and cap < 2**60:
            found.append(max(cap - used, 0))
    return min(found) if found else None


class NotEnoughMemory(ValueError):
    """The run would need more memory than the machine has available."""


def check(system, state) -> MemoryEstimate:
    """Raise NotEnoughMemory (one line) if the run's peak would not fit; returns the
    estimate."""
    est = estimate(system, state)
    free = available_bytes()
    if free is not None and est.added > free:
        raise NotEnoughMemory(
            f"this run needs about {_gib(est.total)} at its peak ({est.describe()}) but only "
            f"{_gib(est.process + free)} are available to it; use fewer particles, a coarser "
            "fluid grid or a machine with more memory")
    return est
