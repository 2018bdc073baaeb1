#!/usr/bin/env bash
# The main job: `granhet` built in release mode, with the arguments given
# (default: the demo scene). Example: bash scripts/run.sh demo --particles 5000
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
if [ "$#" -eq 0 ]; then
  set -- demo
fi
cargo run --release --quiet --bin granhet -- "$@"
