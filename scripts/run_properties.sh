#!/usr/bin/env bash
# A long run of the loop's property tests (needs scripts/install.sh first): CHUNKS chunks of EXAMPLES examples per
# property, each from its own hypothesis seed. Prints one line per chunk; any failing example stops the run.
#   bash scripts/run_properties.sh [EXAMPLES] [CHUNKS] [pytest -k expression]
set -euo pipefail
cd "$(dirname "$0")/.."
examples="${1:-25000}" chunks="${2:-20}" select="${3:-(every_status_keeps_its_promise and not b1) or no_input_makes or reached_optimal_and_relaxed}"
for seed in $(seq 1 "$chunks"); do
  start=$(date +%s)
  LEGSTIFF_PROPERTY_EXAMPLES="$examples" .venv/bin/python -m pytest -x -q -p no:cacheprovider \
    tests/python/test_properties.py -k "$select" --hypothesis-seed="$seed" | tail -1
  echo "chunk $seed: $examples examples per property, seed $seed, $(( $(date +%s) - start )) s"
done
