"""
One solve of the full equations
===============================

A near-spherical membrane ``R = x(1 + f(x))`` in simple shear: the boundary-integral solver
returns the membrane velocity, the tension and the shape's rate ``∂t f``. Two exact checks come
for free: the volume rate ``∫(1+f)² ∂t f d²x`` vanishes, and so does the area rate in the
free-tension mode (exact local inextensibility).
"""

import matplotlib.pyplot as plt
import numpy as np

import bim

# a prolate-ish shape of degree 2 and 4 content, resolved at degree p = 8
degree = 8


def f(x):
    return 0.08 * (3 * x[:, 0] ** 2 - 1) / 2 + 0.02 * x[:, 0] * x[:, 1] + 0.01 * x[:, 2] ** 4


surf = bim.Surface.from_function(f, degree)
sol = bim.solve(surf, lam=2.0, kappa=1.0, flow=bim.SHEAR)

fx = surf.evaluate(sol.points)
volume_rate = np.sum(sol.weights * (1 + fx) ** 2 * sol.dfdt)
print(f"volume rate ∫(1+f)² ∂t f = {volume_rate:.2e}   (exact: 0)")
print(f"tension: mean {np.sum(sol.weights * sol.tension) / (4 * np.pi):.4f}, "
      f"range {sol.tension.min():.4f} .. {sol.tension.max():.4f}")

# %%
# The rate ∂t f on the unit sphere, as a map over longitude and latitude.
lon = np.arctan2(sol.points[:, 1], sol.points[:, 0])
lat = np.arcsin(np.clip(sol.points[:, 2], -1, 1))
fig, ax = plt.subplots(figsize=(6, 3))
sc = ax.scatter(np.degrees(lon), np.degrees(lat), c=sol.dfdt, s=12, cmap="RdBu_r")
fig.colorbar(sc, ax=ax, label="∂t f")
ax.set_xlabel("longitude (°)")
ax.set_ylabel("latitude (°)")
ax.set_title("shape rate in simple shear, λ = 2, Ca = 1, p = 8")
fig.tight_layout()
