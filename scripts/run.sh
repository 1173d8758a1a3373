#!/usr/bin/env bash
# The main job on the embedded default: installs what is needed, builds, and integrates the simulated
# office log in data/ into a trajectory and a map (selfloc integrate), printing where the picture is.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/bin/selfloc integrate data/office.log --out out/office
