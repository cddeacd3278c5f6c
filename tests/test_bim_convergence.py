"""Spectral convergence rate of the full solver in p (cheap case of scripts/bim_convergence.py)."""

from validation.bench import decay_rate, reduced_shape, self_convergence

# ε = 0.2 reduced-model shape (seed 2024), λ = 5, κ = 1, free tension in shear, p = 6..14
# against p = 20: fitted e^{−r p} rates measured r = 0.613 (∂t f) and 0.637 (tension)
RATE_LOWER_BOUND = 0.55


def test_exponential_decay_rate_eps_02():
    r = self_convergence(reduced_shape(0.2, 2024), [6, 8, 10, 12, 14], 20)
    assert decay_rate(r["degrees"], r["err_dfdt"]) > RATE_LOWER_BOUND
    assert decay_rate(r["degrees"], r["err_tension"]) > RATE_LOWER_BOUND
    # monotone: every step of 2 degrees gains
    assert all(b < a for a, b in zip(r["err_dfdt"], r["err_dfdt"][1:], strict=False))
