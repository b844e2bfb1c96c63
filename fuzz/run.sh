#!/bin/sh
# Builds the libFuzzer targets with clang (ASan + UBSan) into build-fuzz/ and runs each for a
# bounded time from its seed corpus in fuzz/corpus/<target>/ (new inputs found go to
# build-fuzz/corpus/<target>/, crashes to build-fuzz/crashes/).
#   fuzz/run.sh [seconds-per-target] [target...]     default 20 s, all targets
# With MSSFEM_FUZZ_RUNS=N each target instead runs exactly N inputs from seed 1 into a fresh
# corpus (seconds is then only a cap): the same inputs on every machine, as the ctest does.
# Exit status is non-zero if a target crashes or a sanitizer reports. Longer runs: e.g.
#   fuzz/run.sh 3600 surface         (or run build-fuzz/fuzz_surface directly, see docs/reliability.md)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(dirname "$here")
out=${MSSFEM_FUZZ_BUILD:-$root/build-fuzz}
seconds=${1:-20}
[ $# -gt 0 ] && shift
targets=${*:-voxel_mask surface resolution}
cxx=${CXX_FUZZ:-clang++-14}
mkdir -p "$out/obj" "$out/crashes"
flags="-std=c++20 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer -Wall -Wextra -Werror -Wno-unused-command-line-argument
  -I$root/mesh/include -isystem /usr/include/eigen3 -DNDEBUG"
# The mesh sources the readers need (no VTK): compiled once, reused by every target.
objs=""
for src in geometry hex_mesh trilinear surface winding off_check ply_check surface_io atomic_file; do
  o="$out/obj/$src.o"
  if [ ! -f "$o" ] || [ "$root/mesh/src/$src.cpp" -nt "$o" ]; then
    echo "fuzz: compiling mesh/src/$src.cpp"
    $cxx $flags -c "$root/mesh/src/$src.cpp" -o "$o"
  fi
  objs="$objs $o"
done
status=0
for t in $targets; do
  exe="$out/fuzz_$t"
  if [ ! -x "$exe" ] || [ "$here/fuzz_$t.cpp" -nt "$exe" ] || [ -n "$(find $out/obj -newer "$exe" -name '*.o')" ]; then
    echo "fuzz: building $exe"
    $cxx $flags -fsanitize=fuzzer "$here/fuzz_$t.cpp" $objs -o "$exe"
  fi
  if [ -n "${MSSFEM_FUZZ_RUNS:-}" ]; then
    corpus=$(mktemp -d)
    budget="-runs=$MSSFEM_FUZZ_RUNS -seed=1"
    echo "fuzz: running $t for $MSSFEM_FUZZ_RUNS inputs (seed 1, at most $seconds s)"
  else
    corpus="$out/corpus/$t"
    mkdir -p "$corpus"
    budget=""
    echo "fuzz: running $t for $seconds s"
  fi
  # Seeds are read-only inputs; the first corpus directory receives the new ones.
  if ! ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1 \
      "$exe" $budget -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=65536 -timeout=10 \
      -print_final_stats=1 -artifact_prefix="$out/crashes/$t-" \
      "$corpus" "$here/corpus/$t" > "$out/$t.log" 2>&1; then
    echo "fuzz: $t FAILED (see $out/$t.log and $out/crashes/)"
    tail -40 "$out/$t.log"
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$out/$t.log" | sed "s/^/fuzz: $t /"
  fi
  if [ -n "${MSSFEM_FUZZ_RUNS:-}" ]; then rm -rf "$corpus"; fi
done
exit $status
