"""What a number of parts costs in refinement's choices, when the price per part is not one number.

Refinement minimizes score + price of the parts.  Mostly that price is ``cost`` per part, a
plain float.  When the price per part follows the decoder's count (pipeline.count_price_factor)
it is lowered because the decoder's count says the object is detailed; that says nothing
about parts beyond the decoder's own count, so those pay the full price again: a ``Price``
with ``unit`` up to ``cap`` parts and ``beyond`` for each one after.  (Without that,
completion at the lowered price covered a subdivided Suzanne, which the decoder read as 21
parts, with 31 thin plates; with it, 15 parts.)

The functions take either form, so code that only prunes or merges (which never goes beyond
the count it started from) goes on using a float: ``unit(cost)``.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Price:
    unit: float  # per part, for the first ``cap`` parts
    cap: int
    beyond: float  # per part beyond ``cap``

    def __mul__(self, k):
        return Price(self.unit * k, self.cap, self.beyond * k)

    __rmul__ = __mul__


def total(cost, n):
    """What ``n`` parts cost: ``cost`` a float (per part) or a Price."""
    return unit(cost) * n + surcharge(cost, n)


def surcharge(cost, n):
    """What ``n`` parts cost beyond ``unit(cost)`` each: what the cap adds back on the parts
    beyond it (on any part, whatever its own price: a row's members pay less, rows.py)."""
    if isinstance(cost, Price):
        return (cost.beyond - cost.unit) * max(0, n - cost.cap)
    return 0.0


def change(cost, n_new, n_old):
    """What going from ``n_old`` parts to ``n_new`` costs (negative: what it saves)."""
    if isinstance(cost, Price):
        return total(cost, n_new) - total(cost, n_old)
    return cost * (n_new - n_old)  # as one product: a float price gives what it always gave


def unit(cost):
    """The price per part within the cap (for pruning and merging, which only remove parts)."""
    return cost.unit if isinstance(cost, Price) else cost
