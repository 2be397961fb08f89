#!/bin/sh
# tests/faults/run.sh - planted faults: each plant of tests/faults/plants.txt
# goes into its own copy of the tree, the golden frames are re-blessed as a
# careless change would (make golden-update), and the tests run. Every plant
# must make a check fail that passes without it (or kill a test program).
#
# usage: tests/faults/run.sh [options] [NAME...]     (no NAME: every plant)
#   --check          only check that every plant's fragment is in the tree
#   --list           list the plants: name, file, expected catchers
#   --catchers       run only each plant's expected test programs (fast;
#                    enough to show make test fails), not all of them
#   --tests "A B"    run only these test programs (e.g. "test_physics test_render")
#   --base DIR       keep the unplanted build and its test outputs in DIR and
#                    reuse them on the next run (to run plants in parallel:
#                    one invocation per plant, all with the same --base,
#                    after one has prepared it)
#   --keep           keep each plant's tree (under the base directory)
# Environment: MAKEFLAGS as usual (default -j2 for the builds).
# Exit status: 0 when every plant ran was caught by its expected test
# program(s); 1 when one was missed or caught only by others; 2 when the
# plants file is wrong for this tree (a fragment not found, or found twice)
# or a build failed.
set -u
LC_ALL=C
export LC_ALL
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
plants="$here/plants.txt"
check_only=0 list=0 catchers=0 tests="" base="" keep=0
while [ $# -gt 0 ]; do
    case "$1" in
    --check) check_only=1 ;;
    --list) list=1 ;;
    --catchers) catchers=1 ;;
    --tests) shift; tests="$1" ;;
    --base) shift; base="$1" ;;
    --keep) keep=1 ;;
    -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
    -*) echo "faults: unknown option '$1'" >&2; exit 2 ;;
    *) break ;;
    esac
    shift
done

# The plants file's blocks, as "name<TAB>file<TAB>catch" lines; or, with
# "apply NAME DIR", the plant applied to DIR/file. Fragments must occur
# exactly once: a missing one is the loud failure a refactor calls for.
plant_tool() {
    perl -e '
use strict; use warnings;
my ($mode, $plants, $root, $want) = @ARGV;
open my $fh, "<", $plants or die "faults: cannot read $plants\n";
my (@p, %c);
my $flush = sub { push @p, {%c} if %c; %c = (); };
while (my $l = <$fh>) {
    chomp $l;
    next if $l =~ /^#/;
    if ($l =~ /^\s*$/) { $flush->(); next; }
    $l =~ /^(name|file|catch|what|find|replace): ?(.*)$/ or die "faults: $plants line $.: not a key: $l\n";
    die "faults: $plants line $.: $1 given twice\n" if exists $c{$1};
    $c{$1} = $2;
}
$flush->();
my (%seen, $bad);
for my $q (@p) {
    for my $k (qw(name file catch what find replace)) {
        die "faults: plant " . ($q->{name} // "?") . ": no $k\n" unless defined $q->{$k} && length $q->{$k};
    }
    die "faults: plant $q->{name} named twice\n" if $seen{$q->{name}}++;
}
my @sel = grep { !defined $want || $_->{name} eq $want } @p;
die "faults: no plant named $want (see --list)\n" if defined $want && !@sel;
for my $q (@sel) {
    my $path = "$root/$q->{file}";
    my $text = do { local $/; open my $f, "<", $path or do { print STDERR "faults: FAIL: plant $q->{name}: cannot read $q->{file}\n"; $bad = 1; next }; <$f> };
    my ($n, $at) = (0, -1);
    while (($at = index($text, $q->{find}, $at + 1)) >= 0) { $n++; }
    if ($n != 1) {
        print STDERR "faults: FAIL: plant $q->{name}: its fragment is found $n times in $q->{file} (must be once):\n    $q->{find}\n";
        $bad = 1; next;
    }
    if ($mode eq "list") { print "$q->{name}\t$q->{file}\t$q->{catch}\t$q->{what}\n"; }
    elsif ($mode eq "apply") {
        my $i = index($text, $q->{find});
        substr($text, $i, length $q->{find}) = $q->{replace};
        open my $o, ">", $path or die "faults: cannot write $path\n";
        print $o $text; close $o;
    }
}
exit($bad ? 2 : 0);
' "$@"
}

if [ "$#" -gt 0 ]; then
    sel=""
    for n in "$@"; do
        plant_tool list "$plants" "$root" "$n" > /dev/null || { echo "faults: re-target plant $n" >&2; exit 2; }
        sel="$sel $n"
    done
else
    all=$(plant_tool list "$plants" "$root") || { echo "faults: the plants file does not fit this tree: re-target the plants above" >&2; exit 2; }
    sel=$(echo "$all" | cut -f1)
fi
[ -n "$sel" ] || { echo "faults: no plants" >&2; exit 2; }
count=$(echo $sel | wc -w)
if [ "$list" = 1 ]; then
    for n in $sel; do plant_tool list "$plants" "$root" "$n"; done
    exit 0
fi
if [ "$check_only" = 1 ]; then
    echo "faults: all $count plants' fragments found once in the tree"
    exit 0
fi

# ------------------------------------------------- the unplanted base
if [ -z "$base" ]; then
    base=$(mktemp -d "${TMPDIR:-/tmp}/alf-faults.XXXXXX") || exit 2
    own_base=1
else
    mkdir -p "$base" || exit 2
    base=$(cd "$base" && pwd)
    own_base=0
fi
: "${MAKEFLAGS:=-j2}"
export MAKEFLAGS
tree="$base/tree"
if [ ! -f "$base/ready" ]; then
    echo "faults: copying the tree to $tree and building it (log $base/build.log)"
    rm -rf "$tree" && mkdir -p "$tree" || exit 2
    (cd "$root" && tar --exclude=./build --exclude=./.git -cf - .) | (cd "$tree" && tar -xf -) || exit 2
    if ! make -C "$tree" all > "$base/build.log" 2>&1 || ! make -C "$tree" golden-update >> "$base/build.log" 2>&1; then
        echo "faults: FAIL: the unplanted tree does not build (see $base/build.log)" >&2
        exit 2
    fi
    mkdir -p "$base/baseline"
    touch "$base/ready"
fi

all_tests=$(cd "$tree" && ls build/tests/ | grep '^test_' | tr '\n' ' ')

# The checks that fail in a run's output, one key per line: the program and
# the first 52 characters of the check's name (check.h pads names to 52),
# and "died" for a program that ended before its summary.
fail_keys() {
    awk -v prog="$2" '
        /^FAIL / { k = substr($0, 6, 52); sub(/ +$/, "", k); print prog ": " k }
        /^!! .* exited/ { print prog ": died" }' "$1" | sort
}

# The baseline output of one test program, run once per base.
baseline() {
    if [ ! -f "$base/baseline/$1.out" ]; then
        (cd "$tree" && sh tests/run.sh "build/tests/$1") > "$base/baseline/$1.tmp" 2>&1
        mv "$base/baseline/$1.tmp" "$base/baseline/$1.out"
        n=$(fail_keys "$base/baseline/$1.out" "$1" | wc -l)
        [ "$n" -gt 0 ] && echo "faults: baseline: $1 has $n failing check(s) without any plant; those are not counted" >&2
    fi
    fail_keys "$base/baseline/$1.out" "$1"
}

caught=0 missed=0 elsewhere=0 broken=0
report="$base/report.$$.txt"
: > "$report"
for name in $sel; do
    line=$(plant_tool list "$plants" "$root" "$name") || exit 2
    file=$(echo "$line" | cut -f2)
    expect=$(echo "$line" | cut -f3)
    what=$(echo "$line" | cut -f4)
    p="$base/plant-$name"
    rm -rf "$p"
    cp -a "$tree" "$p" || exit 2
    rm -f "$p/ready"
    plant_tool apply "$plants" "$p" "$name" || exit 2
    touch "$p/$file"
    echo "faults: $name: $what ($file)"
    if ! make -C "$p" all > "$p/build.log" 2>&1; then
        echo "faults: FAIL: $name does not build (see $p/build.log): fix its replacement" >&2
        broken=$((broken + 1))
        continue
    fi
    make -C "$p" golden-update > "$p/golden.log" 2>&1
    if [ -n "$tests" ]; then run="$tests"
    elif [ "$catchers" = 1 ]; then run="$expect"
    else run="$all_tests"; fi
    by=""
    for t in $run; do
        [ -x "$p/build/tests/$t" ] || { echo "faults: FAIL: no test program $t" >&2; exit 2; }
        baseline "$t" > "$p/$t.base"
        (cd "$p" && sh tests/run.sh "build/tests/$t") > "$p/$t.out" 2>&1
        fail_keys "$p/$t.out" "$t" > "$p/$t.keys"
        new=$(comm -13 "$p/$t.base" "$p/$t.keys")
        if [ -n "$new" ]; then
            by="$by $t"
            echo "$new" | head -3 | sed "s/^/    new failure: /"
            k=$(echo "$new" | wc -l)
            [ "$k" -gt 3 ] && echo "    ... and $((k - 3)) more"
        fi
    done
    missing=""
    for t in $expect; do
        case " $by " in *" $t "*) ;; *) case " $run " in *" $t "*) missing="$missing $t" ;; esac ;; esac
    done
    if [ -z "$by" ]; then
        echo "faults: MISSED $name: no check failed in$(echo " $run" | head -c 200)"
        echo "MISSED $name" >> "$report"
        missed=$((missed + 1))
    elif [ -n "$missing" ]; then
        echo "faults: CAUGHT $name by$by, but not by the expected$missing: fix plants.txt"
        echo "ELSEWHERE $name by$by" >> "$report"
        elsewhere=$((elsewhere + 1))
    else
        echo "faults: CAUGHT $name by$by"
        echo "CAUGHT $name by$by" >> "$report"
        caught=$((caught + 1))
    fi
    [ "$keep" = 1 ] || rm -rf "$p"
done
echo "faults: $count plants: $caught caught as expected, $elsewhere caught elsewhere, $missed missed, $broken not built"
cat "$report"
rm -f "$report"
[ "$own_base" = 1 ] && [ "$keep" = 0 ] && rm -rf "$base"
[ "$broken" -gt 0 ] && exit 2
[ "$missed" -gt 0 ] || [ "$elsewhere" -gt 0 ] && exit 1
exit 0
