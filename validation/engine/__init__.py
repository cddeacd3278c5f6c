"""The sweep engine: independent tasks on dask.distributed with a resumable result store.

Physics-free: it imports neither :mod:`bim` nor :mod:`reduced`, and names no package. Modules:
:mod:`~validation.engine.sweep` (the :class:`~validation.engine.sweep.Sweeper`),
:mod:`~validation.engine.store` (the content-addressed store),
:mod:`~validation.engine.deps` (a task's sources, derived from its imports: they key the store),
:mod:`~validation.engine.output` (JSON conversion and progress bars).
"""
