"""Benchmarks and accuracy studies of the full solver and the sweep engine.

Each module is the library side of one script of ``scripts/`` (the script parses the
arguments and writes the data file):

- :mod:`~validation.benchmarks.accuracy`: p = 16-32 on a TT shape;
- :mod:`~validation.benchmarks.convergence`: spectral self-convergence in p;
- :mod:`~validation.benchmarks.stress`: what breaks first, and how loudly;
- :mod:`~validation.benchmarks.lambda_c_points`: critical λ at Δ = 0.05;
- :mod:`~validation.benchmarks.speed_reference`: reference answers for speed work;
- :mod:`~validation.benchmarks.solver_speed`: the solver's run time against p;
- :mod:`~validation.benchmarks.dynamics`: TT states and λ_c;
- :mod:`~validation.benchmarks.evolve`: time stepping;
- :mod:`~validation.benchmarks.evolve_precision`: work-precision and order of the time stepping;
- :mod:`~validation.benchmarks.reduced_speed`: the reduced model;
- :mod:`~validation.benchmarks.sweep_speed`: the sweep engine;
- :mod:`~validation.benchmarks.threads`: BLAS threads in plain processes.
"""
