"""The bridge between the full boundary-integral solver (`bim`) and the reduced model (`reduced`).

The command line (``python -m validation SUBCOMMAND ... --json``) is the public contract, see
``docs/interface.md``: every subcommand prints one JSON object on stdout with ``--json``,
logs and progress go to stderr, and plots and human-readable tables are written under ``out/``.

Packages, one job each: :mod:`validation.bridge` (the full solver's F2/F4 projections and every
appendix coefficient extracted from them), :mod:`validation.studies` (the full-equation studies
of the paper's predictions), :mod:`validation.engine` (the physics-free sweep engine and its
result store), :mod:`validation.benchmarks` (run time and accuracy of the solvers). The front:
:mod:`validation.cli`, :mod:`validation.report` (the errata report of ``make run``),
:mod:`validation.tasks` (the catalogue of sweep tasks), :mod:`validation.bench` (the
work-precision benchmark).
"""

__all__ = ["main"]


def main(argv=None):
    """Run the command line (see :mod:`validation.cli`)."""
    from validation.cli import main as _main

    return _main(argv)
