"""Memoised lookups on the curves tables the package owns (:func:`own_table`), by the table's identity: a calibrated
lookup filters and interpolates the same shipped table many times (each kind of sets, the widening's neighbours, on
and off the axis, the off-axis columns).

Layer: trust.
"""
from __future__ import annotations

from collections import OrderedDict

import pandas as pd

__all__ = ["own_table"]


#: Results of the lookup's filters and of :func:`stereo_uq.trust.curve_interp.curves_at`, by the identity of the
#: curves table they were computed from (kept alive beside them) and the arguments. Only tables this package owns and
#: never modifies are memoised (:func:`own_table`: the shipped curves and the memo's own results), so a caller's table
#: changed in place is never answered from a stale entry; :func:`stereo_uq.trust.curve_interp.curves_at` hands out
#: copies.
_MEMO: OrderedDict = OrderedDict()
_OWN: dict = {}


def own_table(df: pd.DataFrame) -> pd.DataFrame:
    """Mark ``df`` as a table this package owns and never modifies (its lookups may be memoised); returns it."""
    _OWN[id(df)] = df
    return df


def _memo(fn, curves: pd.DataFrame, *args):
    """``fn(curves, *args)`` (``args`` hashable), memoised where ``curves`` is a table the package owns (a table it
    returns then owned too: shared, never to be modified)."""
    if _OWN.get(id(curves)) is not curves:
        return fn(curves, *args)
    key = (fn.__name__, id(curves), args)
    hit = _MEMO.get(key)
    if hit is not None and hit[0] is curves:
        _MEMO.move_to_end(key)
        return hit[1]
    out = fn(curves, *args)
    out = own_table(out) if isinstance(out, pd.DataFrame) else out
    _MEMO[key] = (curves, out)
    if len(_MEMO) > 1024:
        _MEMO.popitem(last=False)
    return out
