#!/usr/bin/env bash
# The main job: `granhet` built in release mode, with the arguments given
# (default: `biaxial`, the paper's test). Example: bash scripts/run.sh demo
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
if [ "$#" -eq 0 ]; then
  set -- biaxial
fi
cargo run --release --quiet --bin granhet -- "$@"
