#!/usr/bin/env bash
# Runs one fuzz target to a plateau and prints its figures:
#   fuzz/run.sh TARGET [PLATEAU_S [MAX_S]]
# A plateau is PLATEAU_S seconds (default 120) without a new input in the corpus (AFL++'s
# AFL_EXIT_ON_TIME); MAX_S (default 1800) caps the run. Needs `cargo install cargo-afl` and
# `cargo afl build --release` in fuzz/. Crashes and hangs land in fuzz/out/TARGET/default/.
set -euo pipefail
cd "$(dirname "$0")"
target=$1
plateau=${2:-120}
max=${3:-1800}
mkdir -p out
AFL_NO_UI=1 AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 \
    AFL_EXIT_ON_TIME=$plateau AFL_EXIT_WHEN_DONE=0 \
    cargo afl fuzz -V "$max" -t 2000 -i "seeds/$target" -o "out/$target" \
    "target/release/$target" > "out/$target.log" 2>&1 || true
stats=out/$target/default/fuzzer_stats
get() { awk -F' *: *' -v k="$1" '$1 == k { print $2 }' "$stats"; }
start=$(get start_time)
last=$(get last_update)
found=$(get last_find)
# last_find is 0 when the run found nothing new (a resumed corpus): the whole run then
since=$(( found > 0 ? last - found : last - start ))
printf '%s\texecs %s\ttime %ss\tcycles %s\tcorpus %s\tedges %s\tcrashes %s\thangs %s\tlast new input %ss before the end\tstability %s\n' \
    "$target" "$(get execs_done)" "$((last - start))" "$(get cycles_done)" "$(get corpus_count)" "$(get edges_found)" \
    "$(get saved_crashes)" "$(get saved_hangs)" "$since" "$(get stability)"
