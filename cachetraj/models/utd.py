"""The UTD (orienteering) model of the paper as a Pyomo ``ConcreteModel``.

Directed-flow formulation with arc variables ``x[i, j]`` and visit variables ``y[i]``:

* flow in = flow out = ``y[i]`` at every optional location;
* closed tour (start = end): the start is left at most once and entered as often as left,
  so the empty tour ``(s, s)`` is allowed; path (start != end): the start is left once and
  never entered, the end entered once and never left;
* ``sum d[i, j] x[i, j] <= budget + MODEL_SLACK`` (the checker allows ``BUDGET_TOL``);
* maximise ``sum score[i] y[i]`` (start and end are fixed visited; their score is constant).

Subtour elimination comes in three formulations (``formulation=``):

``"lazy"`` (default, for the engines)
    Subtour cuts of a valid form, not the paper's printed (wrong) one: for ``S`` avoiding
    start and end and ``k`` in ``S``, ``sum_{i in S, j not in S} x[i, j] >= y[k]``. They
    live in ``model.subtour_cuts``, **empty at build time** and filled lazily by an engine
    (:func:`add_subtour_cut`; ``cachetraj.solve_model``). Handed to a plain MILP solver as
    built, this model is a relaxation: its "optimal" tour may include disjoint cycles and
    overstate the score.
``"flow"`` (complete)
    Single-commodity flow: the start sends one unit to every visited location along the
    chosen arcs, ``flow[i, j] <= (M - 1) x[i, j]`` (``flow[s, j] <= M x[s, j]``), ``M`` the
    number of locations other than the start a tour may visit; every location other than
    the start keeps one unit, ``inflow - outflow = y[i]`` (rows ``flow_balance``). A
    cycle that avoids the start could receive no flow, so every integer solution is one
    tour: any Pyomo MILP solver (``appsi_highs``, ``scip``, ...) solves this model
    correctly as it is. Weaker LP bound than the cuts (slower on large instances); the
    engines accept it too (its cuts are then redundant).
``"time"`` (complete, strongest)
    Arrival-time flow: ``arrival[i, j]`` is the time at which the tour reaches ``j`` by arc
    ``(i, j)`` (0 on an unused arc). It leaves the start at 0 (``arrival[s, j] = d[s, j]
    x[s, j]``) and grows by each hop, ``sum_j arrival[i, j] - sum_j arrival[j, i] = sum_j
    d[i, j] x[i, j]`` at every location but the start and a path's end (rows
    ``arrival_balance``), within the window of the arc's head, ``(to_i + d[i, j]) x[i, j] <=
    arrival[i, j] <= (budget - back_j) x[i, j]`` (rows ``arrival_early``,
    ``arrival_late``; ``to`` and ``back`` the shortest times from the start and to the end).
    A cycle that avoids the start would grow for ever, so every integer solution is one
    tour within the budget. Its LP also forbids what the budget row alone lets through, a
    fraction of a tour longer than the budget beside a shorter one, since the long tour's
    later arrivals miss their windows: gr137-gen3-50's root LP (every subtour cut, the
    arcs a tour better than 3 954 may use) falls from 4 222 to 3 995, the optimum being
    3 954. Twice the columns of ``"lazy"``; the engines separate subtour cuts on it too.

Locations that fit in no tour (shortest times ``s -> i -> e`` over the budget) keep their
``y`` fixed at 0 and arcs that fit in no tour are not created, so the model stays exact while
smaller. Shortest times, not direct ones, because explicit matrices may break the triangle
inequality.
"""

from __future__ import annotations

import math
import os
from collections.abc import Collection, Iterable, Iterator

import numpy as np
import pyomo.environ as pyo

from cachetraj.distances import check_matrix_size
from cachetraj.errors import InputError, TooLarge
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.paths import detours, reachable_within

#: Slack of the budget row: nine tenths of the checker's ``BUDGET_TOL``, so that a tour the
#: checker accepts by round-off (a 1e-9 hop on a zero budget) is not cut off, while the tenth
#: left over covers the feasibility tolerance the branch-and-cut engine gives SCIP.
MODEL_SLACK = 0.9 * BUDGET_TOL

#: Environment variable capping the arc variables of an exact model (a count: ``5e5``).
ARC_LIMIT_VARIABLE = "CACHETRAJ_ARC_LIMIT"
#: Default cap: two million arcs. Pyomo takes about 30 us and 0.5 kB an arc to build (160 000
#: arcs: 5 s, 90 MB), so this is a minute and 1 GB before a solver starts; 16 000 locations a
#: budget does not prune would be 256 million.
DEFAULT_ARC_LIMIT = 2_000_000
#: Methods that solve an instance without the exact model.
WITHOUT_MODEL = ("heuristic",)


class ModelTooLarge(TooLarge):
    """The exact model would have more than :func:`arc_limit` arc variables."""


#: The UTD-structured model every exact engine takes: component -> what it is. A model built
#: on :func:`build_utd_model` has them all (and may add variables, constraints, objective).
UTD_COMPONENTS: dict[str, str] = {
    "instance": "the Instance the model is built on",
    "start": "the start's index",
    "end": "the end's index",
    "A": "the set of arcs (i, j)",
    "x": "binary arc variables x[i, j] over A",
    "y": "binary visit variables y[i]",
    "arcs_out": "dict: location -> the heads of its arcs",
    "arcs_in": "dict: location -> the tails of its arcs",
    "subtour_cuts": "the ConstraintList subtour cuts go to",
}


def check_utd_model(model: pyo.ConcreteModel, *, engine: str) -> None:
    """Refuse a model without a component of :data:`UTD_COMPONENTS`, naming what is missing.

    Raises
    ------
    InputError
        ``<engine> needs a UTD-structured model; it has no <component> (<what it is>)``.
    """
    for name, what in UTD_COMPONENTS.items():
        if not hasattr(model, name):
            raise InputError(
                f"{engine} needs a UTD-structured model (see cachetraj.models.build_utd_model); "
                f"it has no {name!r} ({what})"
            )


def _arc_blocks(
    instance: Instance, ok: np.ndarray, to: np.ndarray | None, back: np.ndarray | None
) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The arcs between the locations of ``ok``, a block of tails at a time: ``(tails,
    heads, mask)``, ``mask[r, c]`` whether arc ``(tails[r], heads[c])`` is in the model;
    ``to``, ``back``: prune by the budget (``None``: no pruning).

    Blocks of about a million entries keep the temporaries small at 16 000 locations, where
    the whole mask alone would take 256 MB and its sums of times 2 GB.
    """
    metric = instance.metric
    s, e = instance.start, instance.end
    heads = np.flatnonzero(ok)
    step = max(1, (1 << 20) // max(1, len(heads)))
    for first in range(0, len(heads), step):
        tails = heads[first : first + step]
        mask = tails[:, None] != heads[None, :]  # no loops
        if not instance.closed:  # a path never enters its start nor leaves its end
            mask &= (heads != s)[None, :] & (tails != e)[:, None]
        if to is not None:
            # the sums of an arc-by-arc test, in its order: the same arcs to the bit (the
            # matrix's rows once it is built, else computed: the same numbers)
            times = metric.block(tails, heads)
            length = to[tails, None] + times + back[None, heads]
            mask &= length <= instance.budget + BUDGET_TOL
        yield tails, heads, mask


def _arcs(instance: Instance, prune: bool) -> tuple[list[tuple[int, int]], np.ndarray]:
    """The model's arcs (by tail, then head, in index order) and the mask of the locations
    they may touch (all unless ``prune``).

    Raises
    ------
    ModelTooLarge
        Over :func:`arc_limit` arcs, checked before any is listed.
    """
    ok, to, back = _prune(instance, prune)
    _check_arc_count(instance, _count(instance, ok, to, back), prune)
    arcs: list[tuple[int, int]] = []
    for tails, heads, mask in _arc_blocks(instance, ok, to, back):
        rows, columns = np.nonzero(mask)
        arcs.extend(zip(tails[rows].tolist(), heads[columns].tolist(), strict=True))
    return arcs, ok


def model_arcs(instance: Instance, *, prune: bool = True) -> list[tuple[int, int]]:
    """The arcs :func:`build_utd_model` creates (with ``prune``: those some tour within the
    budget can use)."""
    return _arcs(instance, prune)[0]


def _prune(instance: Instance, prune: bool, direct: bool = False):
    """The mask of the locations arcs may touch and the detours that prune them (``None``
    without pruning); ``direct``: the direct times as the detours, which needs no matrix
    (they are the shortest where the times obey the triangle inequality)."""
    if not prune:
        return np.ones(instance.n, dtype=bool), None, None
    if direct:
        n, metric, everyone = instance.n, instance.metric, np.arange(instance.n)
        to = metric.pairs(np.full(n, instance.start), everyone)
        back = metric.pairs(everyone, np.full(n, instance.end))
    else:
        to, back = detours(instance)
    return reachable_within(instance, to, back), to, back


def _count(instance: Instance, ok: np.ndarray, to, back) -> int:
    return sum(int(mask.sum()) for *_, mask in _arc_blocks(instance, ok, to, back))


def count_arcs(instance: Instance, *, prune: bool = True) -> int:
    """Arc variables :func:`build_utd_model` would create, counted without building it."""
    return _count(instance, *_prune(instance, prune))


def arc_limit() -> int:
    """The most arc variables an exact model is built with: ``$CACHETRAJ_ARC_LIMIT`` or
    :data:`DEFAULT_ARC_LIMIT`."""
    text = os.environ.get(ARC_LIMIT_VARIABLE, "").strip().replace("_", "")
    if not text:
        return DEFAULT_ARC_LIMIT
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise InputError(
            f"must be a number of arcs such as 2000000 or 5e5, got {text!r}",
            field=ARC_LIMIT_VARIABLE,
        )
    return int(value)


def check_model_size(instance: Instance) -> None:
    """Refuse (:class:`ModelTooLarge`) an instance whose exact model, pruned by the budget,
    has more than :func:`arc_limit` arcs; the engines call it before any other work.

    Where the times obey the triangle inequality and the dense matrix is not built yet, the
    arcs are counted from the metric by blocks of rows, so that a refusal builds no matrix.
    """
    n = instance.n
    if n * (n - 1) <= arc_limit():
        return  # not even every arc would be too many
    direct = instance.metric.triangle and not instance.metric.has_matrix
    if direct:
        check_matrix_size(n)  # the engines would build it: refused as it would be
    _check_arc_count(instance, _count(instance, *_prune(instance, True, direct)), prune=True)


def _check_arc_count(instance: Instance, count: int, prune: bool) -> None:
    limit = arc_limit()
    if count > limit:
        pruned = " after pruning by the budget" if prune else ""
        raise ModelTooLarge(
            f"{instance.n} locations give an exact model of {count:,} arc variables{pruned}, "
            f"over the limit of {limit:,} (set {ARC_LIMIT_VARIABLE} to change it); "
            f"method {' or '.join(map(repr, WITHOUT_MODEL))} works without it"
        )


#: Subtour-elimination formulations of :func:`build_utd_model`.
FORMULATIONS = ("lazy", "flow", "time")


def build_utd_model(
    instance: Instance,
    *,
    prune: bool = True,
    formulation: str = "lazy",
    arcs: Collection[tuple[int, int]] | None = None,
) -> pyo.ConcreteModel:
    """Build the UTD model of ``instance``.

    The default ``formulation="lazy"`` has no subtour elimination until an engine adds
    cuts: solve it with ``cachetraj.solve_model`` (or ``ct.solve``), not with a plain
    ``SolverFactory``, whose answer would be an upper bound only. ``formulation="flow"``
    is complete: any MILP solver solves it as it is.

    Parameters
    ----------
    instance
        The instance (its dense travel-time matrix is used).
    prune
        Drop arcs and fix visits that no tour within the budget can use (exact).
    formulation
        ``"lazy"`` (subtour cuts added by an engine, the default) or ``"flow"``
        (single-commodity flow, complete) or ``"time"`` (arrival-time flow, complete and of
        the strongest LP bound); see the module docstring.
    arcs
        Keep only these arcs (``None``: all). The model then holds only the tours that use
        them, e.g. those a reduced-cost test left for the tours better than a known one.

    Returns
    -------
    pyomo.environ.ConcreteModel
        Components: ``N`` (location indices), ``A`` (arcs), ``x``, ``y``, ``d``, ``score``,
        ``flow_out``, ``flow_in``, ``start_once``, ``budget_limit``, ``subtour_cuts``
        (empty), ``objective``; with ``formulation="flow"`` also ``flow`` and
        ``flow_balance``, with ``"time"`` ``arrival``, ``arrival_balance``, ``arrival_early``
        and ``arrival_late``. Plain attributes ``instance``, ``start``, ``end``, ``arcs_out``,
        ``arcs_in`` describe the graph for the cut separators, ``formulation`` the form.
    """
    if formulation not in FORMULATIONS:
        raise InputError(
            f"unknown formulation {formulation!r}; choose {', '.join(FORMULATIONS)}",
            field="formulation",
        )
    s, e = instance.start, instance.end
    all_arcs, ok = _arcs(instance, prune)
    if arcs is not None:
        keep = set(arcs)
        all_arcs = [arc for arc in all_arcs if arc in keep]
    arcs = all_arcs
    times = instance.times
    m = pyo.ConcreteModel(name=f"utd {instance.name}".strip())
    m.instance = instance
    m.start, m.end = s, e
    m.N = pyo.Set(initialize=range(instance.n), ordered=True)
    m.A = pyo.Set(initialize=arcs, dimen=2, ordered=True)
    m.d = pyo.Param(m.A, initialize={(i, j): float(times[i, j]) for i, j in arcs})
    m.score = pyo.Param(m.N, initialize=dict(enumerate(map(float, instance.scores))), mutable=True)
    m.x = pyo.Var(m.A, domain=pyo.Binary)
    m.y = pyo.Var(m.N, domain=pyo.Binary)

    m.arcs_out = {i: [] for i in range(instance.n)}
    m.arcs_in = {i: [] for i in range(instance.n)}
    for i, j in arcs:
        m.arcs_out[i].append(j)
        m.arcs_in[j].append(i)

    for i in m.N:
        if i in (s, e):
            m.y[i].fix(1)
        elif not ok[i]:
            m.y[i].fix(0)

    def out_rule(m, i):
        if i in (s, e):
            return pyo.Constraint.Skip  # the start: start_once; a path's end has no arcs out
        return _relation(sum(m.x[i, j] for j in m.arcs_out[i]) == m.y[i])

    def in_rule(m, i):
        if i == e and not instance.closed:
            return _relation(sum(m.x[j, i] for j in m.arcs_in[i]) == 1)
        if i == s:
            # closed tour: entered as often as left; path: never entered (no arcs created)
            if not instance.closed:
                return pyo.Constraint.Skip
            entered = sum(m.x[j, i] for j in m.arcs_in[i])
            return _relation(entered == sum(m.x[i, j] for j in m.arcs_out[i]))
        return _relation(sum(m.x[j, i] for j in m.arcs_in[i]) == m.y[i])

    m.flow_out = pyo.Constraint(m.N, rule=out_rule)
    m.flow_in = pyo.Constraint(m.N, rule=in_rule)
    leave = sum(m.x[s, j] for j in m.arcs_out[s])
    m.start_once = pyo.Constraint(rule=_relation(leave <= 1 if instance.closed else leave == 1))
    length = sum(m.d[a] * m.x[a] for a in m.A)
    m.budget_limit = pyo.Constraint(rule=_relation(length <= instance.budget + MODEL_SLACK))
    m.subtour_cuts = pyo.ConstraintList()
    m.formulation = formulation
    if formulation == "flow":
        _add_flow(m, ok)
    elif formulation == "time":
        add_arrival_times(m)
    m.objective = pyo.Objective(expr=sum(m.score[i] * m.y[i] for i in m.N), sense=pyo.maximize)
    return m


def round_trip_fits(
    instance: Instance, arcs: Collection[tuple[int, int]], visits: np.ndarray
) -> bool:
    """Whether a closed tour of ``instance`` can fly from its start straight out to one
    location of ``visits`` (a mask) and back over ``arcs`` within the model's budget row.

    Then a tour that leaves its start is as good as the empty one (scores are not
    negative), so requiring it to leave keeps an optimal tour.
    """
    if not instance.closed:
        return False
    s, limit, times = instance.start, instance.budget + MODEL_SLACK, instance.times
    back = {i for i, j in arcs if j == s}  # not a set of every arc: there may be millions
    return any(
        i == s and visits[j] and j in back and times[s, j] + times[j, s] <= limit for i, j in arcs
    )


def require_departure(m: pyo.ConcreteModel) -> bool:
    """Make the UTD-structured model's ``start_once`` an equality (its closed tour leaves the
    start) where :func:`round_trip_fits` in it; whether it did.

    Stronger, not only smaller: with the start left by ``a < 1`` the LP may visit a fraction
    ``a`` of a tour ``1 / a`` times as long. Not for a fleet, whose UAVs may rightly stay home.
    """
    open_visits = np.array([not (m.y[i].fixed and m.y[i].value == 0) for i in m.N])
    if not round_trip_fits(m.instance, m.A, open_visits):
        return False
    m.start_once.set_value((1, m.start_once.body, 1))
    return True


def _add_flow(m: pyo.ConcreteModel, ok: np.ndarray) -> None:
    """Single-commodity flow rows (see the module docstring): complete subtour elimination."""
    s = m.start
    # locations other than the start a tour may visit (a path's end included)
    receivers = int(ok.sum()) - 1
    capacity = {a: float(receivers if a[0] == s else max(receivers - 1, 0)) for a in m.A}
    m.flow = pyo.Var(m.A, bounds=lambda m, i, j: (0.0, capacity[i, j]))
    m.flow_capacity = pyo.Constraint(
        m.A, rule=lambda m, i, j: m.flow[i, j] <= capacity[i, j] * m.x[i, j]
    )

    def balance_rule(m, i):
        if i == s or not ok[i]:
            return pyo.Constraint.Skip
        inflow = sum(m.flow[j, i] for j in m.arcs_in[i])
        outflow = sum(m.flow[i, j] for j in m.arcs_out[i])
        return _relation(inflow - outflow == m.y[i])

    m.flow_balance = pyo.Constraint(m.N, rule=balance_rule)


def arrival_windows(
    instance: Instance, tails: np.ndarray, heads: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per arc ``tails -> heads``: its time, and the earliest and latest time the tour may
    reach its head by it (``to_i + d`` and ``budget - back_j`` of the module docstring; the
    time itself on the arcs out of the start). The latest is below the earliest, or below
    0, on an arc no tour within the budget can use."""
    to, back = detours(instance)
    times = instance.times[tails, heads].astype(float)
    early = np.where(tails == instance.start, times, to[tails] + times)
    late = instance.budget + MODEL_SLACK - np.where(heads == instance.end, 0.0, back[heads])
    return times, early, late


def add_arrival_times(m: pyo.ConcreteModel) -> None:
    """Add the arrival-time flow of the module docstring to a UTD-structured model (over its
    arcs ``A``, times ``d`` and the budget of its instance): complete subtour elimination
    that also ties the budget to every arc."""
    s, e = m.start, m.end
    arcs = list(m.A)
    tails = np.array([i for i, _ in arcs], dtype=np.int64)
    heads = np.array([j for _, j in arcs], dtype=np.int64)
    _, earliest, latest = arrival_windows(m.instance, tails, heads)
    early = dict(zip(arcs, earliest.tolist(), strict=True))
    late = dict(zip(arcs, np.maximum(latest, 0.0).tolist(), strict=True))
    m.arrival = pyo.Var(m.A, bounds=lambda m, i, j: (0.0, late[i, j]))
    m.arrival_early = pyo.Constraint(
        m.A,
        rule=lambda m, i, j: (
            m.arrival[i, j] == m.d[i, j] * m.x[i, j]
            if i == s
            else m.arrival[i, j] >= early[i, j] * m.x[i, j]
        ),
    )
    m.arrival_late = pyo.Constraint(
        m.A,
        rule=lambda m, i, j: (
            pyo.Constraint.Skip if i == s else m.arrival[i, j] <= late[i, j] * m.x[i, j]
        ),
    )

    def balance_rule(m, i):
        if i in (s, e) or not (m.arcs_out[i] or m.arcs_in[i]):
            return pyo.Constraint.Skip
        leaving = sum(m.arrival[i, j] - m.d[i, j] * m.x[i, j] for j in m.arcs_out[i])
        return _relation(leaving - sum(m.arrival[j, i] for j in m.arcs_in[i]) == 0)

    m.arrival_balance = pyo.Constraint(m.N, rule=balance_rule)


def _relation(relation):
    """A constraint rule's value: a sum over no arcs leaves a plain bool, which Pyomo refuses."""
    if relation is True:
        return pyo.Constraint.Skip
    if relation is False:
        return pyo.Constraint.Infeasible
    return relation


def add_subtour_cut(model: pyo.ConcreteModel, subset: Iterable[int], k: int):
    """Add ``sum_{i in S, j not in S} x[i, j] >= y[k]`` to ``model.subtour_cuts``.

    ``subset`` must avoid the start and the end and contain ``k``. Returns the new
    constraint (so that persistent solvers can be told about it).
    """
    members = set(subset)
    if model.start in members or model.end in members or k not in members:
        raise ValueError("a subtour cut's set must avoid start and end and contain k")
    leaving = [model.x[i, j] for i in members for j in model.arcs_out[i] if j not in members]
    return model.subtour_cuts.add(sum(leaving) >= model.y[k])


def tour_from_values(model: pyo.ConcreteModel, arc_values: dict) -> list[int]:
    """Follow the arcs with value > 0.5 from the start; the start-to-end part of a solution."""
    succ = {i: j for (i, j), v in arc_values.items() if v > 0.5}
    tour = [model.start]
    while True:
        nxt = succ.get(tour[-1])
        if nxt is None or (len(tour) > 1 and tour[-1] == model.end):
            break
        tour.append(nxt)
        if nxt == model.end or len(tour) > len(succ) + 1:
            break
    if model.start == model.end and len(tour) == 1:
        tour.append(model.end)  # empty closed tour
    return tour
