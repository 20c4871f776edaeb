#!/usr/bin/env bash
# The reduced protocol of issue 21 on this machine, 2 worker processes (run again to resume).
# ANCHORS: a directory with the probe and MpC/Mp/M binaries (default ../shared/anchors/bin).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
export PATH="${ANCHORS:-$(pwd)/../shared/anchors/bin}:$PATH"
exec nice -n 10 .venv/bin/planhrc bench --workers 2 \
  --planners builtin,fast-downward,lapkt,probe,madagascar --runs 3 --timeout 30 \
  --csv docs/evaluation/bench.csv --no-plots
