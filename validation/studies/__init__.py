"""The full-equation studies of the paper's predictions (λ_c, Tables 1–2, TT angles, Fig. 1).

Modules: :mod:`~validation.studies.full` (the full equations beside the reduced model),
:mod:`~validation.studies.fig1` (Fig. 1 at Δ = 0.43), :mod:`~validation.studies.termwise`
(which part of the model moves a prediction).
"""
