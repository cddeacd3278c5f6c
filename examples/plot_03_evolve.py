"""
An evolution of the full equations
==================================

A shape released in simple shear evolves by ``∂t f = v·n`` with free tension: the area and
the volume are conserved by the physics, and their drift measures the integrator. The shape's
cross-section in the shear plane is drawn at a few times.
"""

import matplotlib.pyplot as plt
import numpy as np

import bim

degree = 8


def f(x):
    return 0.12 * (3 * x[:, 0] ** 2 - 1) / 2


surf = bim.Surface.from_function(f, degree)
traj = bim.evolve(surf, lam=1.0, kappa=1.0, flow=bim.SHEAR, t_end=2.0, t_out=[0.1, 0.3, 0.6, 1.0],
                  rtol=1e-4)
print("times:", traj.times)
print(f"area drift {np.ptp(traj.area):.1e}, volume drift {np.ptp(traj.volume):.1e}")

# %%
# Cross-sections in the shear plane (z = 0): within about one strain unit the shape turns to
# its tank-treading inclination and stays there (t = 1 and t = 2 coincide).
phi = np.linspace(0, 2 * np.pi, 361)
ring = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
fig, ax = plt.subplots(figsize=(5, 5))
for t, s in zip(traj.times, traj.surfaces, strict=True):
    r = 1 + s.evaluate(ring)
    ax.plot(r * ring[:, 0], r * ring[:, 1], label=f"t = {t:g}")
ax.set_aspect("equal")
ax.set_xlabel("x (flow)")
ax.set_ylabel("y (gradient)")
ax.legend()
fig.tight_layout()
