"""Reproduce the paper's figures from the four example scenes next to this file.

    python examples/paper.py --out paper-figures [--quick] [--force]

The same as ``python -m pygranhet paper --scenes examples/specimen_{a,b,c,d}.toml``
(see ``pygranhet.paper``): specimens A-D are run, the figures and ``summary.json``
are written to ``--out``. Needs the package installed (``scripts/env.sh`` and
``maturin develop --release``, or ``pip install .[plot,progress]``).
"""

import sys
from pathlib import Path

from pygranhet.paper import main

HERE = Path(__file__).resolve().parent
SCENES = [str(HERE / f"specimen_{k}.toml") for k in "abcd"]

if __name__ == "__main__":
    sys.exit(main(["--scenes", *SCENES, *sys.argv[1:]]))
