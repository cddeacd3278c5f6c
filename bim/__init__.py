"""Spectral boundary-integral Galerkin solver for a vesicle in a linear Stokes flow.

Public interface (see /work/shared/spec/API.md): :class:`Surface`, :class:`SHGrid`,
:func:`solve`, :class:`Solution`, the membrane forces, and the layer-operator assembly.
"""

from ._threads import blas_threads, set_blas_threads
from .flows import SHEAR
from .errors import EvolutionError, NoSteadyState
from .force import bending_force, helfrich_force, tension_force
from .operators import LayerOperators, assemble_layers, sphere_blocks
from .sh import SHGrid, resample
from .solver import (
                     DIRECT_MAX_DEGREE,
                     DIRECT_MAX_DEGREE_SINGLE,
                     FLOW_TRACE_TOL,
                     GMRES_TOL,
                     ConvergenceWarning,
                     Prepared,
                     Solution,
                     prepare,
                     solve,
                     system_matrix,
)
from .rates import dfdt_coeffs, sphere_rates
from .surface import Surface

__all__ = [
    "EvolutionError",
    "NoSteadyState",
    "dfdt_coeffs",
    "sphere_rates",
    "SHEAR",
    "blas_threads",
    "set_blas_threads",
    "Surface",
    "SHGrid",
    "resample",
    "solve",
    "prepare",
    "Prepared",
    "system_matrix",
    "DIRECT_MAX_DEGREE",
    "DIRECT_MAX_DEGREE_SINGLE",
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
