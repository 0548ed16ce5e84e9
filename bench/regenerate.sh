#!/usr/bin/env bash
# Re-runs the shipped benchmarks and rewrites what is made from their results: the result folders
# under bench/results/ (records, CSV, charts), bench/RESULTS.md, and README.md's result blocks
# (between `<!-- results:NAME begin -->` and `<!-- results:NAME end -->`).
#
# Usage: bench/regenerate.sh [--no-build] [--resume] [NAME...]
#   NAME   a harness config (bench/configs/NAME.json, results in bench/results/NAME/), a
#          micro-benchmark (bench/NAME.cpp, results in bench/results/micro/NAME.json), or
#          `cachegrind` (cache behaviour against tiling under valgrind, bench/results/cachegrind/);
#          default: every config but quick.json, every micro-benchmark, then cachegrind.
#          `--list` prints them.
#   --no-build  use build/ci as it is (default: configure and build the ci preset first)
#   --resume    continue an interrupted run of a config instead of starting it afresh
#   --report    only rewrite RESULTS.md and the README blocks from the result files
# A config runs into bench/results/NAME.new/ and replaces bench/results/NAME/ only when it has
# finished, so an interrupted run keeps the previous results (and --resume continues it).
# Environment: VF_BENCH_REPETITIONS (micro-benchmarks, default 1: medians when > 1).
set -euo pipefail
cd "$(dirname "$0")/.."

build=1
resume=0
report_only=0
names=()
configs_all=$(cd bench/configs && ls *.json | sed 's/\.json$//' | grep -vx quick)
micro_all=$(cd bench && ls *_bench.cpp | sed 's/\.cpp$//')
for arg in "$@"; do
  case "$arg" in
    --no-build) build=0 ;;
    --resume) resume=1 ;;
    --report) report_only=1 ;;
    --list) echo "configs:" $configs_all; echo "micro-benchmarks:" $micro_all cachegrind; exit 0 ;;
    -*) echo "regenerate: unknown option $arg (see the head of $0)" >&2; exit 2 ;;
    *) names+=("$arg") ;;
  esac
done
if [ ${#names[@]} -eq 0 ] && [ $report_only -eq 0 ]; then
  names=($configs_all $micro_all cachegrind)
fi
# pyenv and virtualenv pythons often lack Debian's python3-matplotlib, which plot.py needs.
python=python3
python3 -c 'import matplotlib' 2>/dev/null || python=/usr/bin/python3
for name in "${names[@]}"; do
  if [ "$name" != cachegrind ] && [ ! -f "bench/configs/$name.json" ] && [ ! -f "bench/$name.cpp" ]; then
    echo "regenerate: '$name' is neither bench/configs/$name.json nor bench/$name.cpp" >&2
    exit 2
  fi
done

if [ $report_only -eq 0 ]; then
  if [ $build -eq 1 ]; then
    cmake --preset ci >/dev/null
    cmake --build --preset ci -j2
  fi
  volflow=build/ci/apps/volflow
  [ -x "$volflow" ] || { echo "regenerate: $volflow not built" >&2; exit 1; }
  echo "regenerate: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), commit $(git rev-parse --short HEAD)"
  for name in "${names[@]}"; do
    start=$(date +%s)
    if [ -f "bench/configs/$name.json" ]; then
      out="bench/results/$name"
      fresh="--overwrite"
      [ $resume -eq 1 ] && fresh="--resume"
      # The reference images are cached across runs in the finished folder; keep them.
      if [ -d "$out/reference-cache" ] && [ ! -d "$out.new/reference-cache" ]; then
        mkdir -p "$out.new" && cp -r "$out/reference-cache" "$out.new/"
      fi
      "$volflow" bench "bench/configs/$name.json" -o "$out.new" $fresh
      rm -rf "$out.old"
      [ -d "$out" ] && mv "$out" "$out.old"
      mv "$out.new" "$out"
      rm -rf "$out.old"
    elif [ "$name" = cachegrind ]; then
      # One thread, one ZSWEEP frame of the built-in mesh at 256^2 per tile grid (bench/README.md).
      rm -rf bench/results/cachegrind.new
      "$python" bench/plot.py cachegrind --volflow "$volflow" -o bench/results/cachegrind.new \
        --size 256x256 --tiles 1x1,2x2,4x4,8x8,16x16,32x32
      rm -rf bench/results/cachegrind
      mv bench/results/cachegrind.new bench/results/cachegrind
    else
      mkdir -p bench/results/micro
      "build/ci/bench/$name" --benchmark_out="bench/results/micro/$name.json.new" \
        --benchmark_out_format=json --benchmark_counters_tabular=true \
        --benchmark_repetitions="${VF_BENCH_REPETITIONS:-1}" \
        --benchmark_report_aggregates_only="$([ "${VF_BENCH_REPETITIONS:-1}" -gt 1 ] && echo true || echo false)"
      mv "bench/results/micro/$name.json.new" "bench/results/micro/$name.json"
    fi
    echo "regenerate: $name took $(( $(date +%s) - start )) s"
  done
fi
"$python" bench/report.py
