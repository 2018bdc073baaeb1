"""``python -m pygranhet paper``: the command line of :func:`pygranhet.paper.run` (part
of :mod:`pygranhet.paper`)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from pygranhet import _native
from pygranhet.paper.pipeline import run
from pygranhet.paper.scenes import SPECIMENS


def parser() -> argparse.ArgumentParser:
    """The command line of ``python -m pygranhet paper``."""
    p = argparse.ArgumentParser(
        prog="python -m pygranhet paper",
        description="Run specimens A-D of the paper and write its figures and summary.json.",
    )
    p.add_argument("--out", required=True, help="output directory (made if missing)")
    p.add_argument(
        "--quick", action="store_true", help="reduced specimens (about 1000 disks, to 12 %%)"
    )
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument(
        "--scenes",
        nargs=len(SPECIMENS),
        metavar="TOML",
        help="scenes of specimens A-D (default: the paper preset with seeds 1-4)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument(
        "--reuse",
        action="store_true",
        help="analyse again the complete runs in OUT/runs whose scene is unchanged",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: parse ``argv``, run, return the exit status (2: invalid
    arguments or existing outputs, 1: a failed run)."""
    p = parser()
    args = p.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    try:
        run(
            args.out,
            quick=args.quick,
            force=args.force,
            scenes=args.scenes,
            progress=not args.quiet,
            reuse=args.reuse,
        )
    except (ValueError, FileExistsError) as e:
        p.error(str(e))
    except _native.GranhetError as e:
        print(f"{p.prog}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0
