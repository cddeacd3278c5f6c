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
:mod:`~validation.studies.summary` (Tables 1–2 from the stored studies). The studies behind the
stored data files (each run by a few-line script of ``scripts/``):
:mod:`~validation.studies.cainf` (λ_c∞ scans and critical points),
:mod:`~validation.studies.cainf_terms` (the Ca → ∞ gap piece by piece),
:mod:`~validation.studies.degree_study` (λ_c0 over Δ and p, the resolution ladder),
:mod:`~validation.studies.angles_store` (TT angle curves read back from a result store),
:mod:`~validation.studies.study_runs` (the full study and Fig. 1 runs),
:mod:`~validation.studies.reference_coefficients` (the stored coefficient reference), with
:mod:`~validation.studies.records` (portable paths and command histories of the records).
:mod:`validation.tasks` lists every task.
"""
