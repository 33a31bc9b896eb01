#!/usr/bin/env bash
# Re-run every published result in docs/results with the arguments it was made with.
# Usage: bash docs/results/regenerate.sh [FOLDER ...]   (no argument: all of them)
# Each run goes to a fresh temporary folder first (a results folder never mixes runs);
# its outputs then replace the published ones. Files a folder holds besides a run's outputs
# (pool-ardusub's README.md and scripts) are kept. tune-bluerov2 (a 40-minute study) is not
# re-run here: `adroc tune --vehicle bluerov2 --seed 1 ...` (see docs/results/tune-bluerov2/tune.log).
set -euo pipefail
cd "$(dirname "$0")/../.."
declare -A RUNS=(
  [pool-paper]="pool --preset paper"
  [pool-paper-x10]="pool --preset paper --repeats 10 --no-figures"
  [pool-released-code]="pool --preset released-code"
  [pool-released-code-x10]="pool --preset released-code --repeats 10 --no-figures"
  [pool-ardusub]="pool --preset paper --actuation ardusub --no-figures"
  [pool-paper-ardusub-x10]="pool --preset paper --actuation ardusub --repeats 10 --no-figures"
  [pool-adroc-plus]="pool --preset adroc-plus"
  [pool-adroc-plus-x10]="pool --preset adroc-plus --repeats 10 --no-figures"
  [pool-adroc-plus-ardusub-x10]="pool --preset adroc-plus --actuation ardusub --repeats 10 --no-figures"
  [pool-bluerov2-tuned]="pool --preset bluerov2-tuned --vehicle bluerov2"
  [pool-bluerov2-tuned-x10]="pool --preset bluerov2-tuned --vehicle bluerov2 --repeats 10"
  [limits-paper]="limits --preset paper"
  [limits-adroc-plus]="limits --preset adroc-plus"
  [moving-paper]="moving --preset paper"
  [moving-adroc-plus]="moving --preset adroc-plus"
  [faults-paper]="faults --preset paper"
  [faults-adroc-plus]="faults --preset adroc-plus"
  [multi-diver-paper]="multi-diver --preset paper --no-figures"
  [multi-diver-paper-closest]="multi-diver --config docs/results/configs/paper-closest.toml"
  [multi-diver-adroc-plus]="multi-diver --preset adroc-plus"
  [limits-adroc-plus-ardusub]="limits --preset adroc-plus --actuation ardusub"
  [moving-adroc-plus-ardusub]="moving --preset adroc-plus --actuation ardusub"
  [faults-adroc-plus-ardusub]="faults --preset adroc-plus --actuation ardusub"
  [multi-diver-adroc-plus-ardusub]="multi-diver --preset adroc-plus --actuation ardusub"
  [pool-ardusub-loco-x10]="pool --config examples/ardusub-loco.toml --actuation ardusub --repeats 10 --no-figures"
  [moving-ardusub-loco]="moving --config examples/ardusub-loco.toml --actuation ardusub"
  [faults-ardusub-loco]="faults --config examples/ardusub-loco.toml --actuation ardusub"
  [multi-diver-ardusub-loco]="multi-diver --config examples/ardusub-loco.toml --actuation ardusub"
  [limits-ardusub-loco]="limits --config examples/ardusub-loco.toml --actuation ardusub"
  [ablation-adroc-plus]="ablation --preset adroc-plus --repeats 10 --additions docs/results/configs/adroc-plus-additions.toml"
  [ablation-released-code]="ablation --preset released-code --seed 1"
)
folders=("$@")
[ ${#folders[@]} -eq 0 ] && mapfile -t folders < <(printf '%s\n' "${!RUNS[@]}" | sort)
for folder in "${folders[@]}"; do
  args=${RUNS[$folder]:?"unknown folder $folder"}
  tmp=$(mktemp -d)
  echo "== $folder: adroc experiment $args" >&2
  # shellcheck disable=SC2086
  adroc experiment $args --out "$tmp/run" --quiet
  dest=docs/results/$folder
  mkdir -p "$dest"
  # the run's bookkeeping (run.json: its manifest; *.partial.csv: the resume journal) stays out
  find "$tmp/run" \( -name run.json -o -name '*.partial.csv' \) -delete
  for f in "$tmp"/run/*; do
    rm -rf "${dest:?}/$(basename "$f")"
    cp -r "$f" "$dest/"
  done
  rm -rf "$tmp"
done
