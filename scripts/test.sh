#!/usr/bin/env bash
# The one test command of the README: every Rust test of the workspace, in
# release (the simulator and solver tests are slow unoptimised, and the
# release build is shared with `cargo run --release --example lift_leg`).
# Then the Python bindings, built and installed into a fresh virtual
# environment, tested with pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

# Property tests draw their cases from this seed, so that a run is
# reproducible (a failure here fails the same way again); set
# PROPTEST_RNG_SEED to another number to explore other cases. Cases that
# have failed once are kept in the tests' *.proptest-regressions files and
# run first whatever the seed.
export PROPTEST_RNG_SEED="${PROPTEST_RNG_SEED:-20261214}"

echo "== Comments and docs cite no tracker number or notes item (scripts/check_references.py) =="
python3 scripts/check_references.py

echo "== Each crate's modules import one way, in no circle (scripts/check_module_cycles.py) =="
python3 scripts/check_module_cycles.py

echo "== Rust tests (cargo test --workspace --exclude limb-py --release) =="
# limb-py is a cdylib for Python; it is tested through pytest below.
cargo test --workspace --exclude limb-py --release --locked

echo "== Rust docs: every intra-doc link resolves (cargo doc, warnings are errors) =="
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace --exclude limb-py --release --locked

echo "== Python bindings: build into a fresh virtual environment, then pytest =="
venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
# Builds the wheel with maturin (pip fetches it as the build backend) and
# installs it with numpy and the test extra: pytest, and the optional
# gymnasium, distributed (Dask) and pandas that limb_mpc.gym and sweep use.
"$venv/bin/python" -m pip install --quiet "./crates/limb-py[test]"
# Run from outside the source tree so that the installed package is tested.
status=0
(cd "$venv" && "$venv/bin/python" -m pytest -q "$OLDPWD/crates/limb-py/tests") || status=$?
if [ "$status" -eq 5 ]; then
  echo "pytest collected no tests: failing" >&2
  exit 1
fi
[ "$status" -eq 0 ] || exit "$status"
echo "== Python docstring examples (pytest --doctest-modules) =="
(cd "$venv" && "$venv/bin/python" -m pytest -q --doctest-modules --pyargs limb_mpc) || status=$?
exit "$status"
