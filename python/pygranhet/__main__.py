"""``python -m pygranhet COMMAND``: the package's commands.

- ``paper``: run specimens A–D and write the paper's figures and ``summary.json``
  (see :mod:`pygranhet.paper`; ``python -m pygranhet paper --help``).
- ``study``: run a heterogeneity study (families x levels x seeds) on dask and fit
  the first peak against heterogeneity (see :mod:`pygranhet.study`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to the command's own ``main``; returns the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(
        prog="python -m pygranhet", description=(__doc__ or "").strip().split("\n")[0]
    )
    p.add_argument("command", choices=["paper", "study"], help="what to run")
    if not args or args[0].startswith("-"):
        p.parse_args(args)  # --help, or the missing command: argparse's message and exit 2
        p.error("a command is required")
    p.parse_args(args[:1])
    if args[0] == "study":
        from pygranhet import study

        return study.main(args[1:])
    from pygranhet import paper

    return paper.main(args[1:])


if __name__ == "__main__":
    sys.exit(main())
