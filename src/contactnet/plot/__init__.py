"""Figures: the packing with its force network, and the paper's figures for your data.

Every function takes ``ax=None`` (a new figure when omitted), returns the
Axes and never calls ``show()``.
"""

from ._packing import packing

__all__ = ["packing"]
