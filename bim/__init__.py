"""Spectral boundary-integral Galerkin solver for a vesicle in a linear Stokes flow.

Public interface (see docs/interface.md): :class:`Surface`, :class:`SHGrid`,
:func:`solve`, :class:`Solution`, the membrane forces, and the layer-operator assembly.
"""

from ._checks import FLOW_TRACE_TOL
from ._threads import blas_threads, set_blas_threads
from .dense import system_matrix
from .errors import EvolutionError, NoSteadyState
from .evolve import Trajectory, evolve
from .flows import SHEAR, planar_flow
from .force import bending_force, helfrich_force, tension_force
from .linearisation import Spectrum, spectrum
from .motion import Motion, motion
from .operators import LayerOperators, assemble_layers, sphere_blocks
from .rates import dfdt_coeffs, sphere_rates
from .sh import SHGrid, resample
from .solver import (
    DIRECT_MAX_DEGREE,
    DIRECT_MAX_DEGREE_SINGLE,
    GMRES_TOL,
    ConvergenceWarning,
    Prepared,
    Solution,
    prepare,
    solve,
)
from .stability import Critical, CriticalRotation, critical_lambda, critical_rotation
from .steady import TankTreading, tank_treading
from .surface import Surface

__all__ = [
    "tank_treading",
    "TankTreading",
    "critical_lambda",
    "Critical",
    "critical_rotation",
    "CriticalRotation",
    "spectrum",
    "Spectrum",
    "EvolutionError",
    "NoSteadyState",
    "dfdt_coeffs",
    "sphere_rates",
    "evolve",
    "Trajectory",
    "SHEAR",
    "planar_flow",
    "motion",
    "Motion",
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
