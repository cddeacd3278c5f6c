"""The paper's cubic-order reduced model of a quasi-spherical vesicle in linear flow.

Farutin, Biben & Misbah: ε Df2/Dt = P2[F2], ε² Df4/Dt = P4[F4] with the appendix's coefficients
(or any :class:`CoefficientSet`), the excess-area constraint fixing Z0, TT fixed points and their
stability (λ_c, fold / Hopf), time integration and TT/VB/TB classification, the leading-order
theory, and the paper's Tables 1, 2 and figures. Conventions: docs/conventions.md sections 1-3,
8, 9 and 12 and the module docstrings (basis: ``reduced.basis``; signs of the flow:
``reduced.flows``).
"""

from .basis import (
    eval_f2,
    eval_f4,
    f2_coeffs_from_matrix,
    f2_matrix,
    f4_coeffs_from_monomials,
    f4_monomials,
    project_callable,
    sphere_cubature,
)
from .coefficients import CoefficientSet, paper_parts
from .dynamics import BlowUpError, Trajectory, classify, initial_state, integrate
from .figures import plot_lambda_c, plot_phase_diagram, plot_tt_angle
from .flows import decompose, planar_flow, rotation_flow, simple_shear
from .lot import LOT_OFFSET, LOT_SLOPE, big_lambda, lot_lambda_c, lot_tt_angle
from .model import ReducedModel
from .projections import project_terms, rotation_generators
from .stability import (
    LambdaC,
    RotationC,
    critical_rotation,
    lambda_c_at_kappa,
    lambda_c_ca,
    tt_angle,
    tt_fixed_point,
    tt_spectrum,
    tt_state,
)

# the Tables 1-2 entry point stays reduced.tables.tables (the name `tables` is the submodule)
from .tables import fit_lambda_c, lambda_c, tables_markdown

__all__ = [
    "BlowUpError",
    "CoefficientSet",
    "LOT_OFFSET",
    "LOT_SLOPE",
    "LambdaC",
    "ReducedModel",
    "Trajectory",
    "big_lambda",
    "classify",
    "decompose",
    "eval_f2",
    "eval_f4",
    "f2_coeffs_from_matrix",
    "f2_matrix",
    "f4_coeffs_from_monomials",
    "f4_monomials",
    "fit_lambda_c",
    "initial_state",
    "integrate",
    "lambda_c",
    "lambda_c_at_kappa",
    "critical_rotation",
    "RotationC",
    "lambda_c_ca",
    "lot_lambda_c",
    "lot_tt_angle",
    "paper_parts",
    "planar_flow",
    "plot_lambda_c",
    "plot_phase_diagram",
    "plot_tt_angle",
    "project_callable",
    "project_terms",
    "rotation_flow",
    "rotation_generators",
    "simple_shear",
    "sphere_cubature",
    "tables_markdown",
    "tt_angle",
    "tt_fixed_point",
    "tt_spectrum",
    "tt_state",
]
