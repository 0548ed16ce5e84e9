#!/usr/bin/env bash
# Every test on a fresh machine: install what is missing, check formatting, build with warnings
# as errors and run the tests, then again under ASan+UBSan, then the bench smoke run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
# What the CI cannot run fails instead of passing as a skip: tests on the real datasets
# (../shared/data/real) and the VTK peers (python3-vtk9, xvfb from install-deps.sh).
export VF_REQUIRE_DATA=1 VF_REQUIRE_PEERS=1
jobs="$(nproc)"
stage_start=$SECONDS
stage_done() { echo "-- $1: $((SECONDS - stage_start)) s"; stage_start=$SECONDS; }

echo "== clang-format"
files=$(git ls-files '*.cpp' '*.h' 2>/dev/null || find engine passes datasets apps tests bench -name '*.cpp' -o -name '*.h')
clang-format --dry-run --Werror $files

stage_done "install and format"

echo "== build (ci preset: Release, -Werror)"
cmake --preset ci
cmake --build --preset ci -j"$jobs"
stage_done "ci build"
echo "== tests (ci)"
ctest --preset ci -j"$jobs"
stage_done "ci tests"

echo "== bench smoke (bench/configs/quick.json)"
rm -rf build/ci/bench-quick
./build/ci/apps/volflow bench bench/configs/quick.json -o build/ci/bench-quick
python3 - <<'PY'
import csv, json
rows = [json.loads(line) for line in open("build/ci/bench-quick/results.jsonl")]
assert rows and all(r["status"] == "ok" for r in rows), "bench smoke: a run failed"
assert len(list(csv.DictReader(open("build/ci/bench-quick/results.csv")))) == len(rows)
print(f"bench smoke: {len(rows)} runs parsed")
PY
stage_done "bench smoke"

echo "== build (asan-ubsan: clang, ASan + UBSan, libFuzzer coverage in every library)"
cmake --preset asan-ubsan
cmake --build --preset asan-ubsan -j"$jobs"
stage_done "asan-ubsan build"
echo "== tests (asan-ubsan: every test file, tests named *Slow* excluded)"
ctest --preset asan-ubsan -j"$jobs"
stage_done "asan-ubsan tests"

echo "== ThreadSanitizer (the graph runtime; every render method at 1, 2 and 4 threads)"
# tests/CMakeLists.txt sets the ITT collector (tests/tsan/itt_tsan.cpp) and tests/tsan.supp.
cmake --preset tsan
cmake --build --preset tsan -j"$jobs" --target vf_tsan_tests
ctest --preset tsan -j"$jobs"
stage_done "tsan"

echo "== libFuzzer (built by the asan-ubsan preset): each target briefly, on its seeds and regressions"
fuzzers="off vtk_legacy vtk_xml plot3d nrrd metaimage slc raw_volume scene"
for f in $fuzzers; do
  scratch="$(mktemp -d)"
  seeds=(tests/fuzz/corpus/"$f")
  [ -d tests/fuzz/regressions/"$f" ] && seeds+=(tests/fuzz/regressions/"$f")
  # A fixed seed makes the run repeatable: CI replays the same mutations of the same corpus, so a
  # change that breaks a reader fails every time, and exploring further is a longer run with
  # another seed (tests/fuzz/README.md).
  if ! out="$(./build/asan-ubsan/tests/fuzz/"$f"_fuzz -max_total_time="${VF_FUZZ_SECONDS:-5}" \
      -seed="${VF_FUZZ_SEED:-1}" \
      -rss_limit_mb=2048 -timeout=10 -max_len=4096 -artifact_prefix="$scratch/" \
      "$scratch" "${seeds[@]}" 2>&1)"; then
    echo "$out" | tail -60
    echo "fuzzer $f failed; the input is in $scratch (add it to tests/fuzz/regressions/$f/)"
    exit 1
  fi
  echo "$f: $(echo "$out" | grep -E '^#[0-9]+' | tail -1)"
  rm -rf "$scratch"
done
stage_done "fuzz"
