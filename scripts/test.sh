#!/usr/bin/env bash
# The one test command of the README: every Rust test of the workspace, in
# release (the simulator and solver tests are slow unoptimised, and the
# release build is shared with `cargo run --release --example lift_leg`).
# Later stages (the Python bindings) are appended here.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust tests (cargo test --workspace --release) =="
cargo test --workspace --release --locked
