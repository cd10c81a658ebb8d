"""The linearity network: directed contacts, triplet edges, clusters, thresholds.

:class:`LinearityNetwork` is the graph of one snapshot; its
:meth:`~LinearityNetwork.sweep` (the cluster engine) returns a
:class:`ClusterSweep`; :meth:`~LinearityNetwork.accumulate` the per-r
:class:`SweepSums` without per-seed arrays. Imports from ``tables`` only (never from ``analysis``
or ``plot``).
"""

from ._distributed import check_worker_malloc
from ._network import LinearityNetwork
from ._sweep import ClusterSweep, SweepSums

__all__ = ["ClusterSweep", "LinearityNetwork", "SweepSums", "check_worker_malloc"]
