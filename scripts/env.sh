# Sourced by the other scripts: makes the project's Python environment (.venv) with
# the tools the build and the tests need, and puts it first on PATH. Nothing is
# assumed from the system beyond cargo and python3 (>= 3.11).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
STAMP="$VENV/.granhet-tools"
TOOLS=(
  "cmake>=3.26"        # builds HDF5 from source for the static hdf5-metno feature
  "maturin>=1.9,<2"    # builds the Python extension
  "numpy>=1.26"
  "pytest>=8"
  "h5py>=3.10"         # independent reader of our HDF5 files in the tests
  "ruff>=0.6"
  "matplotlib>=3.8"    # plots (imported lazily by the package)
  "tqdm>=4.66"         # progress bars of runs from Python
  "mypy>=1.11"         # stubtest: _native.pyi against the built module
  "dask[distributed]>=2024.8"  # the heterogeneity study's workers (pygranhet.study)
  "pyarrow>=15"        # the study's results table (Parquet)
)
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "${TOOLS[*]}" ]; then
  "$VENV/bin/python" -m pip install --quiet --upgrade pip
  "$VENV/bin/python" -m pip install --quiet "${TOOLS[@]}"
  printf '%s' "${TOOLS[*]}" > "$STAMP"
fi
export VIRTUAL_ENV="$VENV"
export PATH="$VENV/bin:$PATH"
cd "$ROOT"
