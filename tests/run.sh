#!/bin/sh
# Runs each test program, sums their "-- NAME: P ok, F failed" lines and
# prints the total as "N passed, N failed". A program that dies before its
# summary counts as one failure.
pass=0; fail=0
for t in "$@"; do
    name=$(basename "$t")
    echo "== $name"
    out=$(mktemp)
    timeout 900 "$t" >"$out" 2>&1; rc=$?
    cat "$out"
    line=$(grep -E "^-- $name: [0-9]+ ok, [0-9]+ failed" "$out" | tail -n 1)
    rm -f "$out"
    if [ -z "$line" ]; then
        echo "!! $name exited with status $rc before its summary"
        fail=$((fail + 1)); continue
    fi
    p=$(echo "$line" | sed -E 's/.*: ([0-9]+) ok.*/\1/')
    f=$(echo "$line" | sed -E 's/.* ([0-9]+) failed/\1/')
    [ "$rc" -ne 0 ] && [ "$f" -eq 0 ] && { echo "!! $name exited with status $rc"; f=1; }
    pass=$((pass + p)); fail=$((fail + f))
done
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
