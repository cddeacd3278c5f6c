"""Imposed linear flows of the solver: ``u∞(X) = G X`` with a traceless 3x3 gradient ``G``.

The reduced model has its own (:func:`reduced.flows.simple_shear`): ``bim`` imports neither
``reduced`` nor ``validation`` (docs/interface.md, layering).
"""

import numpy as np

__all__ = ["SHEAR"]

#: simple shear ``u∞ = (y, 0, 0)`` (unit rate, flow along x, gradient along y); read-only.
SHEAR = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
SHEAR.setflags(write=False)
