"""The registry of contact sub-models: one row per sub-model, and the dispatchers that compile
a row's kernel into the step.

A contact model picks one sub-model per slot (:data:`SLOTS`). Each slot has a module here
(:mod:`.normal`, :mod:`.damping`, :mod:`.tangential`, :mod:`.friction`, :mod:`.rolling`,
:mod:`.twisting`)
that states the slot's *contract* (the signature of its kernels), declares the slot's hooks
with their defaults, and registers its rows: a :class:`SubModel` names its slot, keyword,
kernel, history columns, the pair parameters it reads, its hooks and its analytic test.
Adding a sub-model is one kernel and one :func:`register` call in its slot's module.

Ids and the specialisation code
    A row's id is its place in its slot (the ``"none"`` row, where a slot has one, comes
    first: id 0). :func:`dem.kernels.ids.encode` packs one id per slot and the wall kinds into
    one integer; the step receives it as a numba literal.

Dispatch
    :func:`dispatcher` makes a stub ``f(code, ...)`` callable from numba code, with the
    parameters of the slot's contract (or of the hook's default) after ``code``. When
    ``code`` is a literal (the specialised step) the stub is resolved at typing time to the
    kernel (or hook) of the row that ``code`` names for its slot: the step of a scene contains
    only the sub-models it uses. When ``code`` is a run-time integer (the generic step,
    ``Simulation(specialise=False)``) the stub becomes a chain of branches over every row of
    the slot.

History
    Each row declares its columns of per-contact history. The columns of a combination are
    laid out slot by slot in :data:`HISTORY_ORDER`; :func:`history_offset` gives a slot's
    first column (a constant in the specialised step).

Everything a row refers to must live in this package: the kernels' disk cache is dropped
whenever a file here changes (:mod:`dem.kernels`), and a row changes what a step compiles.
"""

import inspect
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from numba import types
from numba.extending import overload

from ..errors import DemInputError
from . import ids

#: the slots, in the order of their ids in the specialisation code
SLOTS = ("normal", "damping", "tangential", "friction_load", "rolling", "twisting")
assert len(SLOTS) == ids.NSLOTS

#: the order of the slots' columns in a contact's history row: the tangential spring first,
#: then the normal model's (the JKR warm start), then the rolling model's, as in the files
#: of checkpoint format ``dem-checkpoint-1``; the twisting model's (a later slot) last, so
#: that a checkpoint without it keeps its layout
HISTORY_ORDER = ("tangential", "normal", "rolling", "damping", "friction_load", "twisting")


@dataclass(frozen=True, eq=False)
class SubModel:
    """One row of the registry: a sub-model of one slot.

    Parameters
    ----------
    slot, keyword : the slot (one of :data:`SLOTS`) and the user's name of the model.
    kernel : the ``@njit`` kernel, with the signature of its slot's contract.
    test : node id of the analytic test that checks this sub-model
        (``tests/<file>.py::<test>[param]``); ``tests/test_submodels.py`` fails for a row
        whose test does not exist.
    history : columns of per-contact history the kernel owns.
    params : the columns of the pair table the kernel reads (names of ``ids.P_*``).
    hooks : ``{name: @njit function}`` overriding the slot's hooks (see its module).
    inactive : ``f(interaction) -> bool``, True when the model does nothing for that pair
        (e.g. ``mu_r == 0``); a model inactive for every pair of a scene is replaced by
        ``fallback`` (:meth:`dem.ContactModel.reduced_to`) and not compiled in.
    fallback : the keyword replacing an inactive model (default ``"none"``).
    adhesive : normal models: the model has a pull-off force, so that the ``friction_load``
        slot's choice matters (for the others every load is |F_n|).
    reach : normal models: ``f(r_max, pair_rows) -> gap [m]``, the widest gap at which a
        contact still holds (the neighbour list's skin must cover it); None: touching only.
    energy_guard : False where :meth:`dem.Simulation.energy` does not account for the
        model's work (JKR's adhesion), so that the energy-growth guard must stay off.
    requires : ``f(interaction) -> message | None``: what the model needs from a pair's
        coefficients that it lacks (e.g. ``sds`` rolling a spring), None when it has it;
        :meth:`dem.ContactModel.check` raises the message.
    doc : one line for listings.
    id : set by :func:`register`.
    """

    slot: str
    keyword: str
    kernel: Callable
    test: str
    history: int = 0
    params: tuple = ()
    hooks: dict = field(default_factory=dict)
    inactive: Callable[[Any], bool] | None = None
    fallback: str = "none"
    adhesive: bool = False
    reach: Callable | None = None
    energy_guard: bool = True
    requires: Callable[[Any], str | None] | None = None
    doc: str = ""
    id: int = -1


#: slot -> its rows, in id order
ROWS = {slot: [] for slot in SLOTS}
#: slot -> {hook name: default function}
HOOKS = {slot: {} for slot in SLOTS}
#: slot -> the parameter names of its kernels
CONTRACTS = {}


def declare_slot(slot, contract, **hooks):
    """Declare ``slot``: the parameter names of its kernels (``contract``, comma-separated)
    and its hooks with their defaults (``name=@njit function``; a hook's parameters are its
    default's)."""
    CONTRACTS[slot] = tuple(p.strip() for p in contract.split(","))
    HOOKS[slot].update(hooks)


def register(row):
    """Add ``row`` to its slot and return it with its id set."""
    if row.slot not in ROWS:
        raise DemInputError(
            f"sub-model {row.keyword!r}: unknown slot {row.slot!r}; slots: {list(SLOTS)}"
        )
    rows = ROWS[row.slot]
    if any(r.keyword == row.keyword for r in rows):
        raise DemInputError(f"{row.slot} model {row.keyword!r} is registered twice")
    if len(rows) > ids.SLOT_MASK:
        raise DemInputError(
            f"slot {row.slot!r} is full ({ids.SLOT_MASK + 1} models); widen ids.SLOT_BITS"
        )
    if row.slot not in CONTRACTS:
        raise DemInputError(f"slot {row.slot!r} is not declared (declare_slot)")
    if parameters(row.kernel) != CONTRACTS[row.slot]:
        raise DemInputError(
            f"{row.slot} model {row.keyword!r}: kernel parameters "
            f"{parameters(row.kernel)} differ from the slot's contract "
            f"{CONTRACTS[row.slot]}"
        )
    for name, fn in row.hooks.items():
        if name in HOOKS[row.slot] and parameters(fn) != parameters(HOOKS[row.slot][name]):
            raise DemInputError(
                f"{row.slot} model {row.keyword!r}: hook {name!r} parameters "
                f"{parameters(fn)} differ from the default's"
            )
    unknown = set(row.hooks) - set(HOOKS[row.slot])
    if unknown:
        raise DemInputError(
            f"{row.slot} model {row.keyword!r}: unknown hooks "
            f"{sorted(unknown)}; the slot has {sorted(HOOKS[row.slot])}"
        )
    bad = [p for p in row.params if not hasattr(ids, p)]
    if bad:
        raise DemInputError(f"{row.slot} model {row.keyword!r}: unknown pair parameters {bad}")
    if row.keyword == "none" and rows:
        raise DemInputError(f"slot {row.slot!r}: the 'none' model must be registered first")
    row = replace(row, id=len(rows))
    rows.append(row)
    return row


def row_of(slot, code):
    """The row of ``slot`` that the specialisation code ``code`` names."""
    sid = (code >> (SLOTS.index(slot) * ids.SLOT_BITS)) & ids.SLOT_MASK
    rows = ROWS[slot]
    if sid >= len(rows):
        raise DemInputError(f"specialisation code {code}: {slot} id {sid} is not registered")
    return rows[sid]


def _function(row, hook):
    """The kernel of ``row`` (``hook`` None) or its hook, falling back to the slot's default."""
    if hook is None:
        return row.kernel
    return row.hooks.get(hook, HOOKS[row.slot][hook])


def parameters(fn):
    """The parameter names of a (jitted) function."""
    return tuple(inspect.signature(getattr(fn, "py_func", fn)).parameters)


def _source_function(name, params, body, env):
    """A function ``name(*params)`` with ``body`` (indented source), its globals ``env``.
    numba's inliner takes no ``*args``, so the dispatchers spell their parameters out."""
    src = f"def {name}({', '.join(params)}):\n{body}"
    namespace = dict(env)
    exec(compile(src, f"<dem.kernels.registry: {name}>", "exec"), namespace)  # noqa: S102
    return namespace[name]


def dispatcher(slot, hook=None):
    """A stub ``f(code, ...)`` for numba code that calls the kernel of ``slot`` (or its
    ``hook``) of the row named by ``code``, with the parameters of the slot's contract (of
    the hook's default): chosen at typing time when ``code`` is a literal, by run-time
    branches over every row of the slot otherwise."""
    params = CONTRACTS[slot] if hook is None else parameters(HOOKS[slot][hook])
    name = f"{slot}_{hook or 'kernel'}"
    signature = ("code",) + params
    call = ", ".join(params)
    stub = _source_function(
        name,
        signature,
        '    raise NotImplementedError("a slot dispatcher runs in numba-compiled code only")\n',
        {},
    )
    shift = SLOTS.index(slot) * ids.SLOT_BITS

    def select(code, *args):
        if isinstance(code, types.IntegerLiteral):
            fn = _function(row_of(slot, code.literal_value), hook)
            return _source_function("impl", signature, f"    return fn({call})\n", dict(fn=fn))
        if isinstance(code, types.Integer):
            rows = ROWS[slot]
            body = f"    sid = (code >> {shift}) & {ids.SLOT_MASK}\n"
            for row in rows[:-1]:
                body += f"    if sid == {row.id}:\n        return f{row.id}({call})\n"
            body += f"    return f{rows[-1].id}({call})\n"
            env = {f"f{row.id}": _function(row, hook) for row in rows}
            return _source_function("impl", signature, body, env)
        return None

    typer = _source_function(
        "typer", signature, f"    return select({', '.join(signature)})\n", dict(select=select)
    )
    overload(stub, prefer_literal=True, inline="always")(typer)
    return stub


def has_hook(slot, hook):
    """A stub ``f(code) -> bool``: whether the row of ``slot`` named by ``code`` defines
    ``hook`` (a constant in the specialised step)."""

    def stub(code):
        raise NotImplementedError("a slot dispatcher runs in numba-compiled code only")

    stub.__name__ = stub.__qualname__ = f"{slot}_has_{hook}"

    @overload(stub, prefer_literal=True, inline="always")
    def _typer(code):
        if isinstance(code, types.IntegerLiteral):
            value = hook in row_of(slot, code.literal_value).hooks

            def impl(code):
                return value

            return impl
        if isinstance(code, types.Integer):
            shift = SLOTS.index(slot) * ids.SLOT_BITS
            flags = tuple(hook in row.hooks for row in ROWS[slot])

            def impl(code):
                return flags[(code >> shift) & ids.SLOT_MASK]

            return impl
        return None

    return stub


def offsets(slot_ids):
    """{slot: first history column} of the combination ``slot_ids`` (ids in slot order)."""
    out, o = {}, 0
    for slot in HISTORY_ORDER:
        out[slot] = o
        o += ROWS[slot][slot_ids[SLOTS.index(slot)]].history
    return out


def history_offset(slot):
    """A stub ``f(code) -> int``: the first history column of ``slot``'s row in the
    combination ``code`` (a constant in the specialised step)."""

    def stub(code):
        raise NotImplementedError("a slot dispatcher runs in numba-compiled code only")

    stub.__name__ = stub.__qualname__ = f"{slot}_history_offset"
    earlier = tuple(SLOTS.index(s) for s in HISTORY_ORDER[: HISTORY_ORDER.index(slot)])

    @overload(stub, prefer_literal=True, inline="always")
    def _typer(code):
        if isinstance(code, types.IntegerLiteral):
            c = code.literal_value
            value = sum(row_of(SLOTS[s], c).history for s in earlier)

            def impl(code):
                return value

            return impl
        if isinstance(code, types.Integer):
            if not earlier:

                def impl(code):
                    return 0

                return impl
            # the history sizes of the earlier slots' rows, one slot after the other
            shifts = tuple(s * ids.SLOT_BITS for s in earlier)
            bases = tuple(
                sum(len(ROWS[SLOTS[t]]) for t in earlier[:j]) for j in range(len(earlier))
            )
            table = tuple(row.history for s in earlier for row in ROWS[SLOTS[s]])
            n = len(earlier)

            def impl(code):
                o = 0
                for j in range(n):
                    o += table[bases[j] + ((code >> shifts[j]) & ids.SLOT_MASK)]
                return o

            return impl
        return None

    return stub
