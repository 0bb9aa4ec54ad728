"""``sspm tradeoff``: the best achievable objective (theta) as a function of a spec's limit, each point
the answer of ``sspm optimize`` with that one limit changed (the same procedure and guarantee), every
other spec unchanged; two specs give a grid of limits.

The work is shared: steps (a)-(d) do not depend on the specs and run once; the grid stage's spec
*values* do not depend on the limit (only the margins do), so the grid is walked once for every point
(:mod:`.shared`), each point taking its own grid best; every point's refinement runs in one lockstep
(:mod:`.refinement`), first from its own grid best, then warm-started from its neighbours' answers.
Every design evaluated for any point is a candidate of every point, so a looser limit can never give
a worse answer: :attr:`TradeoffResult.breaks` checks it.  :mod:`.limits` holds the limits and the
margins at each of them; :mod:`.result` the typed result.
"""

from .limits import LimitAxis, TradeoffError, grid_values, limit_axis, spec_keys
from .procedure import run_tradeoff
from .result import TradeoffPoint, TradeoffResult

__all__ = ["LimitAxis", "TradeoffError", "TradeoffPoint", "TradeoffResult", "grid_values", "limit_axis",
           "run_tradeoff", "spec_keys"]
