#!/usr/bin/env bash
# The main job on the embedded default: installs what is needed, builds, and runs selfloc on the
# simulated office log in data/ (protocol P1 against the log's reference poses, and one integration
# drawn as a picture).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
mkdir -p out
./build/bin/selfloc pairs data/office.log --json out/office-pairs.json
./build/bin/selfloc match data/office.log 20 24 --svg out/office-match.svg
echo "pictures: out/office-match.svg; figures: out/office-pairs.json"
