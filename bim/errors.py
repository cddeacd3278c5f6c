"""Exceptions of the dynamics (docs/interface.md, "Dynamics of the full equations")."""

__all__ = ["EvolutionError", "NoSteadyState"]


class EvolutionError(RuntimeError):
    """A time evolution stopped: the shape stopped being a resolved radial graph, or a step
    failed. ``time`` is the time reached, ``cause`` a short description."""

    def __init__(self, message, time=None, cause=None):
        super().__init__(message)
        self.time = time
        self.cause = cause


class NoSteadyState(RuntimeError):  # noqa: N818 (docs/interface.md name)
    """No tank-treading state was found (beyond the fold, or Newton failing).

    ``residual`` is the smallest relative residual Newton reached and ``history`` the
    residuals per iteration.
    """

    def __init__(self, message, residual=None, history=None):
        super().__init__(message)
        self.residual = residual
        self.history = [] if history is None else list(history)
