#!/usr/bin/env bash
# Every test: formatting and lints, the Rust tests (unit, integration, doc), the
# Python extension built and its pytest suite. This is what CI runs.
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
echo "== formatting and lints"
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings
ruff check python tests/python examples scripts benches
ruff format --check python tests/python examples scripts benches
echo "== Rust tests"
cargo test --release
echo "== Python extension and tests"
cargo build --release --bin granhet
maturin develop --release --quiet
echo "== stubs against the built module"
python -m mypy.stubtest pygranhet._native
GRANHET_BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/granhet" python -m pytest -q tests/python
