#!/usr/bin/env bash
# The main job on a fresh machine: install what is missing, build Release, render the built-in
# SPX-style scene to volflow.png (and print its stats).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release -j"$(nproc)"
./build/release/apps/volflow render -o volflow.png --stats volflow-stats.json
./build/release/apps/volflow info --builtin
echo "demo: wrote volflow.png and volflow-stats.json"
