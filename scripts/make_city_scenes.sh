#!/usr/bin/env bash
# Writes a ladder of city-sized synthetic BAL scenes (examples/bal/city_scene.h:
# cameras along a street grid, points on facades and the ground, mean track
# length 5, 2800 observations per camera, 30 % gross outliers) into DIR,
# one bzip2-compressed BAL file per size, with the generator's statistics
# next to each (NAME.stats.txt):
#
#   bash scripts/make_city_scenes.sh DIR                 # 100k 300k 1m 2m 5m
#   bash scripts/make_city_scenes.sh DIR 100000 250000   # other sizes
#
# DIR must lie outside the repository (the files are large: about 75 MB of
# .bz2 for the 5 M scene). Each file is written by
#   bundle_adjuster --synthetic_scene=city --city_observations=N --write_bal=...
# Environment overrides: BUNDLE_ADJUSTER (build/examples/bundle_adjuster),
# OUTLIERS (0.3), NOISE (0.3), SEED (42), TRACK_LENGTH (5),
# OBSERVATIONS_PER_CAMERA (2800), EXTENSION (txt.bz2; txt for plain text).
# Generating 5 M observations takes a few seconds; bzip2 compression of its
# ~300 MB of text takes most of the time (see docs/PERFORMANCE.md).
set -euo pipefail

if [[ $# -lt 1 ]]; then
  echo "usage: $0 DIR [NUM_OBSERVATIONS...]" >&2
  exit 2
fi
repo=$(cd "$(dirname "$0")/.." && pwd -P)
dir=$1
shift
sizes=("$@")
[[ ${#sizes[@]} -gt 0 ]] || sizes=(100000 300000 1000000 2000000 5000000)

binary=${BUNDLE_ADJUSTER:-$repo/build/examples/bundle_adjuster}
if [[ ! -x $binary ]]; then
  echo "$0: no bundle_adjuster at $binary (build it, or set BUNDLE_ADJUSTER)" >&2
  exit 1
fi
# Checked before anything is created (realpath -m resolves a path that does
# not exist yet).
resolved=$(realpath -m "$dir")
if [[ $resolved == "$repo" || $resolved == "$repo"/* ]]; then
  echo "$0: $resolved is inside the repository $repo; give a directory outside it" >&2
  exit 1
fi
mkdir -p "$resolved"
dir=$resolved

# 100000 -> 100k, 1000000 -> 1m, 2500000 -> 2500k.
label() {
  local n=$1
  if (( n % 1000000 == 0 )); then echo "$((n / 1000000))m"
  elif (( n % 1000 == 0 )); then echo "$((n / 1000))k"
  else echo "$n"; fi
}

for n in "${sizes[@]}"; do
  if ! [[ $n =~ ^[0-9]+$ ]]; then
    echo "$0: '$n' is not a number of observations" >&2
    exit 2
  fi
  name=city-$(label "$n")
  out=$dir/$name.${EXTENSION:-txt.bz2}
  echo "== $name: $n observations -> $out"
  "$binary" --synthetic_scene=city --city_observations="$n" \
    --city_track_length="${TRACK_LENGTH:-5}" \
    --city_observations_per_camera="${OBSERVATIONS_PER_CAMERA:-2800}" \
    --synthetic_outliers="${OUTLIERS:-0.3}" --synthetic_noise="${NOISE:-0.3}" \
    --seed="${SEED:-42}" --print_statistics --write_bal="$out" | tee "$dir/$name.stats.txt"
done
