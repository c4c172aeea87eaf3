#!/bin/bash
# wfiris beside the Masek port, interleaved eye by eye so that both see the same minute of the machine
# (docs/benchmarks.md, "2026-12-24: interleaved eye by eye").
#
#   benches/interleaved-peer.sh PEER_PYTHON [DATA] [EYES...]
#
# PEER_PYTHON: a Python with the port's requirements (../shared/peers/masek-port/time_peer.py says how to make one).
# DATA: CASIA-IrisV1's folder (default ../shared/data/casia-iris-v1); EYES: its eye folders (default 001 … 010).
# For each eye: wfiris's file → code over the eye's images (criterion, one core), the port's time_peer.py on the
# same images, wfiris again. Each eye's images are linked into a real folder (time_peer.py does not follow
# symlinked folders). Prints one line per measurement; nothing in ../shared is written.
set -euo pipefail
peer_python=${1:?usage: benches/interleaved-peer.sh PEER_PYTHON [DATA] [EYES...]}
root=$(cd "$(dirname "$0")/.." && pwd)
data=$(cd "${2:-$root/../shared/data/casia-iris-v1}" && pwd)
shift $(( $# >= 2 ? 2 : 1 ))
eyes=("$@")
[ ${#eyes[@]} -gt 0 ] || eyes=(001 002 003 004 005 006 007 008 009 010)
peer=$root/../shared/peers/masek-port
cd "$root"
cargo bench -p wfiris-iris --bench recognition --no-run >/dev/null 2>&1
bench=$(ls -t target/release/deps/recognition-* | grep -v '\.d$' | head -1)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
wfiris() {
  WFIRIS_BENCH_IMAGES=$1 "$bench" --bench file_to_code_folder --warm-up-time 1 --measurement-time 3 \
    --sample-size 30 2>&1 | grep -m1 "time:" | sed 's/.*time: *//'
}
for e in "${eyes[@]}"; do
  mkdir -p "$work/$e"
  for f in "$data/$e"/*.jpg; do ln -s "$f" "$work/$e/"; done
  echo "EYE $e $(date +%T) images $(ls "$work/$e" | wc -l)"
  echo "W1 $(wfiris "$work/$e")"
  echo "P $(cd "$peer" && "$peer_python" time_peer.py "$work/$e")"
  echo "W2 $(wfiris "$work/$e")"
done
echo "END $(date +%T)"
