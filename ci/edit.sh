#!/usr/bin/env bash
# Quick start: installs what is missing, then opens the editor on the built-in demo scene.
set -euo pipefail
cd "$(dirname "$0")/.."
bash ci/setup.sh
exec cargo run --release --locked -- edit "$@"
