"""The bridge between the full boundary-integral solver (`bim`) and the reduced model (`reduced`).

The command line (``python -m validation SUBCOMMAND ... --json``) is the public contract, see
``docs/interface.md``: every subcommand prints one JSON object on stdout with ``--json``,
logs and progress go to stderr, and plots and human-readable tables are written under ``out/``.
"""

__all__ = ["main"]


def main(argv=None):
    """Run the command line (see :mod:`validation.cli`)."""
    from validation.cli import main as _main

    return _main(argv)
