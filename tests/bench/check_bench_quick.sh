#!/bin/sh
# check_bench_quick.sh MSSFEM OUTDIR: `mssfem bench --quick` writes bench.csv with the header and
# the required rows (each with a number or nan), and a non-empty bench.md. Timings are never
# asserted here.
set -eu
exe=$1
out=$2
rm -rf "$out"
"$exe" bench --quick --out "$out" > "$out.log" 2>&1 || { tail -20 "$out.log"; exit 1; }
head -1 "$out/bench.csv" | grep -qx 'benchmark,metric,value,unit'
for row in explicit_step,bandwidth_fraction static_shear_beam_8x8x24,mss_over_q1_time \
    static_shear_beam_8x8x24,reference_over_mss_time static_cantilever_16x4x4,mss_over_q1_time \
    scaling_1e6_bricks,seconds explicit_step_full,ratio_to_springs_only realtime_lion,realtime_factor \
    dynamics_cantilever_16x4x4,implicit_over_explicit_equal_time \
    dynamics_cantilever_16x4x4,one_update_step_over_explicit_equal_time; do
  grep -Eq "^$row,(-?[0-9.e+-]+|nan)," "$out/bench.csv" || { echo "missing row $row"; exit 1; }
done
test -s "$out/bench.md"
echo "bench --quick: all required rows present"
