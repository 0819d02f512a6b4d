#!/usr/bin/env bash
# The final phase's lambda rule study of docs/DEFAULT_STUDY.md: the same
# instances run by two builds of the tree that differ only in the default of
# Options::final_lambda_decrease. Each part can run on its own (one core each).
#   bash benchmarks/final_lambda_study.sh PART OUT_DIR LABEL=BUILD_DIR...
# PART: city (45 city scenes, seeds 10-12), bal (the three BAL files),
# colmap (the two shared COLMAP models at 10/30/50 % outliers) or pose
# (132 pose-graph runs, ASKER only). Each LABEL's results go to OUT_DIR/LABEL.
# PART timing: 22 of the pose-graph runs again, the builds alternating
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
colmap_data=../shared/data/colmap
g2o_data=../shared/data/g2o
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
        build=${spec#*=}
        t=$("$build/examples/pose_graph/pose_graph_solver" --input="$input" --method=asker \
              --outlier_fraction=$f --outlier_model=$m --seed=1 \
              --reference="$build/pose_graph_benchmark/$d.reference.csv" --num_threads=1 \
              --max_num_iterations=100 --max_solver_time_in_seconds=30 |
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
  build=${spec#*=}
  dir=$out/$label
  mkdir -p "$dir"
  case $part in
    city)
      for seed in 10 11 12; do
        python3 benchmarks/run_benchmarks.py --binary "$build/examples/bundle_adjuster" \
          --out "$dir/seed$seed" --skip_bal --synthetic= --city "$scenes" --seed "$seed" \
          --city_perturbation_scale 0.022 --extra "--camera_model=ssba --tau=1" \
          --methods=asker --ply_methods= --fresh
      done ;;
    bal)
      python3 benchmarks/run_benchmarks.py --binary "$build/examples/bundle_adjuster" \
        --out "$dir" --synthetic= --extra "--camera_model=ssba --tau=1" \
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
            --method=asker > "$case_dir/asker.log" 2>&1
          echo "$model $fraction $(grep -o 'final cost [0-9.e+-]*' "$case_dir/asker.log")" >> "$dir/colmap.txt"
          rm -rf "$case_dir/corrupted" "$case_dir/oracle" "$case_dir/out"
        done
      done ;;
    pose)
      # (Runs are cached in $build/pose_graph_benchmark/results.jsonl.)
      python3 benchmarks/pose_graph_benchmark.py --build_dir="$build" \
        --datasets=synthetic_2d,synthetic_3d,intel,MITb,FR079 \
        --fractions=0.1,0.3,0.5,0.7 --models=uniform,plausible --seeds=1,2,3 \
        --methods=asker --no_gtsam --max_time=30 --output="$dir/pose_graph.md"
      python3 benchmarks/pose_graph_benchmark.py --build_dir="$build" --datasets=M3500 \
        --fractions=0.1,0.3 --models=uniform,plausible --seeds=1,2,3 \
        --methods=asker --no_gtsam --max_time=30 --output="$dir/pose_graph_m3500.md" ;;
    *) echo "unknown part '$part' (city, bal, colmap or pose)" >&2; exit 2 ;;
  esac
done
