#!/usr/bin/env bash
# Runs one libFuzzer target for a bounded time: the seed corpus (tests/fuzz/corpus/NAME, each
# file of which, regressions included, runs first) is copied so that what the run adds stays
# out of the repository. A crash fails the test and prints the input to add to the corpus.
#   run_fuzzer.sh FUZZER_BINARY CORPUS_DIR SECONDS
set -euo pipefail
fuzzer=$1 corpus=$2 seconds=$3
if [[ ! -x $fuzzer ]]; then
  echo "no fuzz target $fuzzer: deploy/bootstrap.sh --tests builds it (clang)" >&2
  exit 1
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/corpus" "$work/artifacts"
cp "$corpus"/* "$work/corpus/"
cd "$work"
if ! "$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len=8192 \
     -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$work/corpus" 2>"$work/log"; then
  tail -60 "$work/log" >&2
  for f in "$work"/artifacts/*; do
    echo "failing input (base64), add it to $corpus as a regression: $(base64 -w0 "$f")" >&2
  done
  exit 1
fi
grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|DONE" "$work/log" || true
