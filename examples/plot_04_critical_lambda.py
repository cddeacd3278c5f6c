"""
The critical viscosity contrast
===============================

Above a critical viscosity contrast λ_c the tank-treading state is lost: the branch folds (a
real eigenvalue crosses zero) or a complex pair crosses the imaginary axis (Hopf). The full
equations at a low degree beside the paper's reduced model.
"""

import time

import bim
import reduced.stability

delta, ca, degree = 0.05, 1.0, 6
t0 = time.perf_counter()
crit = bim.critical_lambda(delta, 1.0 / ca, degree)
seconds = time.perf_counter() - t0
red = reduced.stability.lambda_c_ca(delta, ca)
print(f"full equations (p = {degree}): λ_c = {crit.lambda_c:.4f} ({crit.kind}), {seconds:.0f} s")
print(f"reduced model:                 λ_c = {red.lambda_c:.4f} ({red.kind})")
