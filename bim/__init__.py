"""Spectral boundary-integral Galerkin solver for a vesicle in a linear Stokes flow.

Public interface (see /work/shared/spec/API.md): :class:`Surface`, :class:`SHGrid`,
:func:`solve`, :class:`Solution`, the membrane forces, and the layer-operator assembly.
"""

from .force import bending_force, helfrich_force, tension_force
from .operators import LayerOperators, assemble_layers, sphere_blocks
from .sh import SHGrid, resample
from .solver import FLOW_TRACE_TOL, GMRES_TOL, ConvergenceWarning, Solution, solve
from .surface import Surface

__all__ = [
    "Surface",
    "SHGrid",
    "resample",
    "solve",
    "Solution",
    "ConvergenceWarning",
    "FLOW_TRACE_TOL",
    "GMRES_TOL",
    "bending_force",
    "tension_force",
    "helfrich_force",
    "assemble_layers",
    "LayerOperators",
    "sphere_blocks",
]
