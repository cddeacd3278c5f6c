"""
A tank-treading state and its spectrum
======================================

Newton on the manifold of fixed volume and area gives the steady tank-treading (TT) shape in
simple shear; its linearisation gives the spectrum. The inclination tends to the leading-order
result ``π/4 − (23λ + 32)/(16√(30π))·√Δ`` as the excess area Δ → 0.
"""

import matplotlib.pyplot as plt
import numpy as np

import bim

delta, lam, ca, degree = 0.05, 3.0, 1.0, 8
tt = bim.tank_treading(delta, lam, 1.0 / ca, degree)
leading = np.pi / 4 - (23 * lam + 32) / (16 * np.sqrt(30 * np.pi)) * np.sqrt(delta)
print(f"inclination {np.degrees(tt.inclination):.3f}° (leading order {np.degrees(leading):.3f}°)")
print(f"mean tension {tt.tension_mean:.4f}, residual {tt.residual:.1e}")
print("leading eigenvalues:", np.round(tt.eigenvalues[:4], 4))

# %%
# All eigenvalues on the manifold: a stable TT state has every real part negative.
fig, ax = plt.subplots(figsize=(5, 4))
ev = np.asarray(tt.eigenvalues)
ax.plot(ev.real, ev.imag, "o", ms=4)
ax.axvline(0, color="k", lw=0.8)
ax.set_xlabel("Re σ")
ax.set_ylabel("Im σ")
ax.set_title(f"TT spectrum, Δ = {delta}, λ = {lam}, Ca = {ca}, p = {degree}")
fig.tight_layout()
