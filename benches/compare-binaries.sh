#!/usr/bin/env bash
# Times the sweep, the CASIA evaluation and the demo through two wfiris binaries, alternately, in one run:
#   bash benches/compare-binaries.sh BEFORE/wfiris AFTER/wfiris [CASIA_DIR]
# (docs/benchmarks.md). Wall-clock times on these machines vary by tens of percent from run to run; the
# instruction counts of `valgrind --tool=callgrind` (see docs/benchmarks.md) do not.
set -euo pipefail
before=$1
after=$2
casia=${3:-../shared/data/casia-iris-v1}
out=$(mktemp -d)
for i in 1 2 3; do
    for b in "$before" "$after"; do
        /usr/bin/time -f "sweep $b %e s" "$b" simulate --format json > /dev/null
    done
done
for i in 1 2 3; do
    for b in "$before" "$after"; do
        /usr/bin/time -f "evaluate $b %e s" "$b" evaluate "$casia" --format json > /dev/null
    done
done
for i in 1 2; do
    for b in "$before" "$after"; do
        rm -rf "$out/demo"
        /usr/bin/time -f "demo $b %e s" "$b" demo --out "$out/demo" > /dev/null 2> "$out/demo.err"
        tail -1 "$out/demo.err"
    done
done
rm -rf "$out"
