"""Analyses of the linearity network: percolation, clusters, forces, scaling.

Public entry points are re-exported here and at the top level of contactnet.
"""

__all__: list[str] = []
