"""An example plugin: a user quantity, loaded by domains/resting.yaml's ``plugins:`` key (or by
``scripts/solve.py SPEC --plugin domains/plugins/resting.py``)."""

from mogan_sym.planning import Quantity, register_quantity
from mogan_sym.planning import predicates as pr


@register_quantity
class RestingPairs(Quantity):
    """How many objects rest directly on the one placed before them (count)."""

    name, unit = "resting", "objects"

    def value(self, s):
        return float(sum(pr.resting_on(s, j, j - 1) for j in range(1, s.size)))

    def bounds(self, s, reach):  # optimistic range of any completion
        v = self.value(s)
        return v, v + len(s.left)
