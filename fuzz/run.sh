#!/usr/bin/env bash
# Run one fuzz target for SECONDS (default 600) on its committed corpus plus
# the seeds (fuzz/seed.sh), in one process, at the lowest priority, then print the
# line of the run table in CONTRIBUTING.md. Usage: fuzz/run.sh TARGET [SECONDS]
set -euo pipefail
cd "$(dirname "$0")"
t=$1
secs=${2:-600}
mkdir -p "corpus/$t" artifacts
log=$(mktemp)
seeds=()
[ -d "seeds/$t" ] && seeds=("seeds/$t")
cmd="nice -n 19 cargo +nightly fuzz run $t corpus/$t seeds/$t -- -max_total_time=$secs -timeout=10 -rss_limit_mb=2048"
set +e
nice -n 19 cargo +nightly fuzz run "$t" "corpus/$t" "${seeds[@]}" -- \
    -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 2>&1 | tee "$log" | grep -v '^#[0-9]*.*\(NEW\|REDUCE\|pulse\)'
rc=${PIPESTATUS[0]}
set -e
runs=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$log" | tail -1 || true)
crashes=$(ls artifacts/"$t" 2>/dev/null | wc -l)
echo "| \`$t\` | ${secs} s | ${runs:-?} | exit $rc, $crashes artifacts | $(date -u +%F) | \`$cmd\` |"
rm -f "$log"
exit "$rc"
