"""The refinements of a front's points in parallel on Dask (a local cluster or ``--scheduler``, the
``sweep`` extra, as ``sspm sweep`` runs): each point's refinement is a task (:func:`refine_alone`: its
space and its starts in, every design it visited out), whose designs then join the shared archive."""

from __future__ import annotations

from typing import Callable

from ..optimize import Archive, DesignSpace, evaluate_into, Evaluated, ORDER, refine, Refinement, \
    SearchProblem, Settings
from .shared import Shared


def refine_alone(space: DesignSpace, settings: Settings, h_held: float, starts: list[dict]) -> tuple[Archive, Refinement]:
    """One point's refinement from ``starts`` (designs), alone: its archive (the starts first) and record."""
    archive = Archive()
    indices = evaluate_into(archive, space, {name: [point[name] for point in starts] for name in ORDER}, "start")
    return archive, refine(SearchProblem(space, settings, h_held), archive, indices.tolist(), lambda text: None)


def _merge(shared: Shared, k: int, archive: Archive, skip: int) -> None:
    """The designs of a task's ``archive`` after its ``skip`` starts, added to the shared archive as point
    ``k``'s."""
    view = shared.view(k)
    part = slice(skip, archive.size)
    if archive.size > skip:
        first = view.size
        view.add(Evaluated({name: archive.points[name][part] for name in ORDER}, archive.theta_deg[part],
                           {name: m[part] for name, m in archive.margins.items()}, archive.tie_value[part],
                           archive.objective[part]), "")
        view.origin[first:] = archive.origin[part]
    shared.sync(view, k)


def refine_on(client) -> Callable:
    """The pool of :func:`~.procedure.run_tradeoff` on the Dask ``client``: every point's refinement a task."""

    def pool(shared: Shared, problems: list[SearchProblem], starts: dict, records: list, say) -> list:
        say(f"step (e): the refinements of {len(starts)} points as Dask tasks")
        futures = {k: client.submit(refine_alone, problems[k].space, problems[k].settings, problems[k].h_held,
                                    [shared.base.point(index) for index in indices], pure=False)
                   for k, indices in starts.items()}
        records = list(records)
        for k, future in futures.items():
            archive, records[k] = future.result()
            _merge(shared, k, archive, len(starts[k]))
        return records

    return pool


def in_process_pool(shared: Shared, problems: list[SearchProblem], starts: dict, records: list, say) -> list:
    """The same tasks one after another in this process (what a cluster would compute)."""
    records = list(records)
    for k, indices in starts.items():
        archive, records[k] = refine_alone(problems[k].space, problems[k].settings, problems[k].h_held,
                                           [shared.base.point(index) for index in indices])
        _merge(shared, k, archive, len(indices))
    return records

