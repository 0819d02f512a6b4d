#!/usr/bin/env bash
# The A/B studies of ASKER's defaults in docs/DEFAULT_STUDY.md (the final
# phase's lambda rule, the final phase's start): the same instances run by
# each candidate, a build of the tree and optionally flags for its ASKER
# runs. Each part can run on its own (one core each).
#   bash benchmarks/ab_study.sh PART OUT_DIR LABEL=BUILD_DIR[:FLAG,FLAG...]...
# e.g. best=build:--final_phase_from_best=1 last=build:--final_phase_from_best=0
# (the flags go to bundle_adjuster, colmap_adjuster and pose_graph_solver
# alike). PART: city (45 city scenes, seeds $SEEDS, default 10-12), bal (the
# three BAL files), colmap (the two shared COLMAP models at 10/30/50 %
# outliers), pose (132 pose-graph runs, ASKER only) or pose_all (217: seven
# graphs at 0-90 %, --linear_solver=auto). Each LABEL's results go to
# OUT_DIR/LABEL.
# PART timing: 22 of the pose-graph runs again, the candidates alternating
# (A B A B per run), wall times into OUT_DIR/timing.txt (run pose first:
# it writes the references this reads).
set -euo pipefail
cd "$(dirname "$0")/.."
part=$1
out=$2
shift 2
scenes=""
for size in 31843x4.1x650 36455x3.22x1736 63551x3.52x1630; do
  for o in 10 20 30 40 50; do scenes+="${scenes:+,}${size}x$o"; done
done
seeds=${SEEDS:-10 11 12}
colmap_data=../shared/data/colmap
g2o_data=../shared/data/g2o
# A spec's build folder, and its flags space-separated ("" without a ':'
# part).
candidate_build() {
  local rest=${1#*=}
  echo "${rest%%:*}"
}
candidate_flags() {
  local rest=${1#*=}
  [ "$rest" = "${rest#*:}" ] && return 0
  echo "${rest#*:}" | tr , ' '
}
if [ "$part" = timing ]; then
  runs=""
  for d in synthetic_2d synthetic_3d intel MITb FR079; do
    for f in 0.3 0.7; do for m in uniform plausible; do runs+=" $d:$f:$m"; done; done
  done
  runs+=" M3500:0.1:uniform M3500:0.1:plausible"
  for run in $runs; do
    IFS=: read -r d f m <<< "$run"
    input=$d
    [ -f "$g2o_data/$d.g2o" ] && input=$g2o_data/$d.g2o
    line="$d $f $m"
    for round in 1 2; do
      for spec in "$@"; do
        build=$(candidate_build "$spec")
        flags=$(candidate_flags "$spec")
        t=$("$build/examples/pose_graph/pose_graph_solver" --input="$input" --method=asker \
              --outlier_fraction=$f --outlier_model=$m --seed=1 \
              --reference="$build/pose_graph_benchmark/$d.reference.csv" --num_threads=1 \
              --max_num_iterations=100 --max_solver_time_in_seconds=30 $flags |
            sed -n 's/^RESULT //p' | python3 -c 'import json,sys; print(json.load(sys.stdin)["time"])')
        line+=" ${spec%%=*}=$t"
      done
    done
    echo "$line" | tee -a "$out/timing.txt"
  done
  exit 0
fi
for spec in "$@"; do
  label=${spec%%=*}
  build=$(candidate_build "$spec")
  flags=$(candidate_flags "$spec")
  dir=$out/$label
  mkdir -p "$dir"
  case $part in
    city)
      for seed in $seeds; do
        python3 benchmarks/run_benchmarks.py --binary "$build/examples/bundle_adjuster" \
          --out "$dir/seed$seed" --skip_bal --synthetic= --city "$scenes" --seed "$seed" \
          --city_perturbation_scale 0.022 --extra "--camera_model=ssba --tau=1 $flags" \
          --methods=asker --ply_methods= --fresh
      done ;;
    bal)
      python3 benchmarks/run_benchmarks.py --binary "$build/examples/bundle_adjuster" \
        --out "$dir" --synthetic= --extra "--camera_model=ssba --tau=1 $flags" \
        --methods=asker --ply_methods= --fresh ;;
    colmap)
      for model in statue_of_liberty ar_final_try; do
        for fraction in 0.1 0.3 0.5; do
          case_dir=$dir/${model}_$fraction
          rm -rf "$case_dir"* && mkdir -p "$case_dir"
          "$build/examples/colmap/colmap_adjuster" --input_path="$colmap_data/$model" \
            --inject_outliers=$fraction --seed=42 --corrupted_path="$case_dir/corrupted" \
            --oracle_path="$case_dir/oracle" --output_type=bin --corrupt_only > "$case_dir/corrupt.log" 2>&1
          mkdir -p "$case_dir/out"
          "$build/examples/colmap/colmap_adjuster" --input_path="$case_dir/corrupted" \
            --output_path="$case_dir/out" --tau=8 --num_threads=1 --progress=false \
            --method=asker $flags > "$case_dir/asker.log" 2>&1
          echo "$model $fraction $(grep -o 'final cost [0-9.e+-]*' "$case_dir/asker.log")" >> "$dir/colmap.txt"
          rm -rf "$case_dir/corrupted" "$case_dir/oracle" "$case_dir/out"
        done
      done ;;
    pose)
      # (Runs are cached in $build/pose_graph_benchmark/results.jsonl.)
      python3 benchmarks/pose_graph_benchmark.py --build_dir="$build" \
        --datasets=synthetic_2d,synthetic_3d,intel,MITb,FR079 \
        --fractions=0.1,0.3,0.5,0.7 --models=uniform,plausible --seeds=1,2,3 \
        --methods=asker --no_gtsam --max_time=30 --solver_flags="$flags" \
        --output="$dir/pose_graph.md"
      python3 benchmarks/pose_graph_benchmark.py --build_dir="$build" --datasets=M3500 \
        --fractions=0.1,0.3 --models=uniform,plausible --seeds=1,2,3 \
        --methods=asker --no_gtsam --max_time=30 --solver_flags="$flags" \
        --output="$dir/pose_graph_m3500.md" ;;
    pose_all)
      python3 benchmarks/pose_graph_benchmark.py --build_dir="$build" \
        --datasets=synthetic_2d,synthetic_3d,intel,MITb,FR079,M3500,sphere2500 \
        --fractions=0.1,0.3,0.5,0.7,0.9 --models=uniform,plausible --seeds=1,2,3 \
        --methods=asker --no_gtsam --max_time=30 --linear_solver=auto \
        --solver_flags="$flags" --output="$dir/pose_graph.md" ;;
    *) echo "unknown part '$part' (city, bal, colmap, pose, pose_all or timing)" >&2; exit 2 ;;
  esac
done
