"""The coefficient bridge: the full solver's F2/F4 projections beside the reduced model's.

Modules: :mod:`~validation.bridge.projection` (the projections of one shape),
:mod:`~validation.bridge.orders` (Taylor coefficients in ε by Cauchy integrals),
:mod:`~validation.bridge.extraction` (every appendix coefficient from the full solver),
:mod:`~validation.bridge.rational` (exact numerators over the printed denominators),
:mod:`~validation.bridge.convergence` (the ε-convergence of F2 and F4 and its orders).
"""
