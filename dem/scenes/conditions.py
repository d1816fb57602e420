"""The stop conditions of the scenes' phases as plain predicates of numbers.

Each scene binds these to its own state in named methods (:class:`dem.scenes.scene.Scene`:
``stopped_growing``, ``budget_spent``, ``feeder_blocked``, ``settled``), which are the
``done`` tests of its phase list. Kept free of any simulation, they can be checked on a few
hand-made numbers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def stopped_growing(samples: Sequence[Sequence[float]], tol: float) -> bool:
    """True once there are at least three ``(time, mass)`` samples, the last mass is > 0, and
    it grew by less than ``tol`` (relative to the last mass) since the sample before."""
    return (
        len(samples) >= 3
        and samples[-1][1] > 0
        and samples[-1][1] - samples[-2][1] < tol * samples[-1][1]
    )


def budget_spent(left: float, mean_particle_mass: float) -> bool:
    """True when what is left of a feed budget [kg] is less than one mean particle."""
    return left < mean_particle_mass


def feeder_blocked(
    pending_mass: float, rate: float, chunk: int, dt: float, mean_particle_mass: float
) -> bool:
    """True when the powder has piled up into the feeder: the mass that found no room
    [kg] exceeds both five chunks of the feed ``rate`` [kg/s] (``chunk`` steps of ``dt`` s)
    and twenty mean particles."""
    return pending_mass > max(5 * rate * chunk * dt, 20 * mean_particle_mass)


def max_speed(v: np.ndarray) -> float:
    """The largest speed [m/s] of an (n, 3) array of velocities (0 for none)."""
    return float(np.sqrt((v**2).sum(axis=1)).max()) if len(v) else 0.0


def slower_than(speed: float, limit: float) -> bool:
    """Settled: the fastest particle that counts is slower than ``limit`` [m/s]."""
    return speed < limit


#: a contact "turns only about its normal" when this share of its relative spin is twist
TWIST_SHARE = 0.9

#: the fastest particles :func:`free_twists` looks at (it is a diagnosis, not a step)
TWIST_LOOK = 200

#: how long [s of simulated time] the same free twisters, and nothing else, may hold up a
#: settle before it is stopped as one that cannot end (:meth:`dem.scenes.scene.Scene.
#: watch_free_twists`): a twist that anything resists decays within a few contact times
#: (microseconds), and this one keeps at least half its rate over the whole window
TWIST_STALL = 0.01


def twist_is_free(model) -> bool:
    """Whether a spin about a contact's normal meets no torque under ``model`` (a
    :class:`dem.ContactModel`): EPSD rolling (in-plane only) and no twisting model. CDT
    and relative rolling oppose the whole spin."""
    return model.rolling == "epsd" and model.twisting == "none"


def free_twists(x, r, v, w, limit: float) -> tuple[int, int, float]:
    """Why a settle did not end: of the particles faster than ``limit`` [m/s] (positions
    ``x`` [m], radii ``r`` [m], velocities ``v`` [m/s], spins ``w`` [rad/s], the ones that
    count), how many touch exactly one other particle and turn against it only about the
    contact normal (a twist: at least :data:`TWIST_SHARE` of the relative spin), and the
    largest such twist rate [rad/s]. Returns ``(fast, twisting, max_rate)``; the
    :data:`TWIST_LOOK` fastest are examined."""
    fast, twisters, rates = free_twisters(x, r, v, w, limit)
    return fast, len(twisters), float(rates.max(initial=0.0))


def free_twisters(x, r, v, w, limit: float) -> tuple[int, np.ndarray, np.ndarray]:
    """:func:`free_twists` with the particles named: ``(fast, indices, rates)``, the count
    of particles faster than ``limit``, the indices (into the arrays) of the free twisters
    among the :data:`TWIST_LOOK` fastest, and their twist rates [rad/s]."""
    x, r, v, w = (np.asarray(a, float) for a in (x, r, v, w))
    speed = np.sqrt((v**2).sum(axis=1))
    fast = np.flatnonzero(speed >= limit)
    found, rates = [], []
    for i in fast[np.argsort(speed[fast])[::-1][:TWIST_LOOK]]:
        d = x - x[i]
        dist = np.sqrt((d**2).sum(axis=1))
        # JKR holds a contact a little beyond touching: 0.2 % of the radii's sum
        touch = np.flatnonzero((dist < 1.002 * (r + r[i])) & (dist > 0))
        if len(touch) != 1:
            continue
        j = touch[0]
        n = -d[j] / dist[j]
        rel = w[i] - w[j]
        twist = float(rel @ n)
        total = float(np.sqrt(rel @ rel))
        if total > 0 and abs(twist) >= TWIST_SHARE * total:
            found.append(i)
            rates.append(abs(twist))
    return len(fast), np.array(found, dtype=np.int64), np.array(rates, dtype=float)
