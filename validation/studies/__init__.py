"""The full-equation studies of the paper's predictions (λ_c, Tables 1–2, TT angles, Fig. 1).

One-point tasks: :mod:`~validation.studies.full_points` (the full equations: a TT state, λ_c at
one κ̄, a branch followed in λ), :mod:`~validation.studies.reduced_points` (the reduced model's
counterparts), :mod:`~validation.studies.motion` (time evolution above the TT border and its
classification). Helpers: :mod:`~validation.studies.shape` (resolution guard and shape
diagnostics), :mod:`~validation.studies.fits` (κ̄ limits and small-Δ fits of λ_c). Studies:
:mod:`~validation.studies.full` (the full equations beside the reduced model),
:mod:`~validation.studies.fig1` (Fig. 1 at Δ = 0.43), :mod:`~validation.studies.termwise`
(which part of the model moves a prediction), :mod:`~validation.studies.area_constraint` (the
reduced model with the f4 part of the excess area in its constraint). The headline verdict:
:mod:`~validation.studies.summary` (Tables 1–2 from the stored studies). :mod:`validation.tasks`
lists every task.
"""
