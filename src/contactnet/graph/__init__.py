"""The linearity network: directed contacts, triplet edges, clusters, thresholds.

Imports from ``tables`` only (never from ``analysis`` or ``plot``).
"""

from ._network import LinearityNetwork

__all__ = ["LinearityNetwork"]
