#!/usr/bin/env bash
# The test suite, as the README gives it: installs the reference toolchain the
# cross-checks run against (NetworkX, networkit, pysocialforce), then runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."

python3 -m pip install --quiet --disable-pip-version-check -r tests/reference/requirements.txt
cargo test --workspace --locked "$@"
