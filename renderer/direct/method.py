"""``direct``: the direct pass itself, the parity check every lit scene carries."""
from ..declarations import Method

METHODS = (
    Method("direct", "emission and shadowed direct light (the parity check)",
           output="direct", component="direct", reference="direct",
           bench_scenes=("cornell",)),
)
