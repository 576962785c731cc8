#!/bin/sh
# test_cli.sh -- end-to-end checks of a built ctgen_sim: exit statuses,
# "nothing written on failure", the CSV header, and the tracking figures
# of Example 3.4-1 (meaningful for planar2). Usage: test_cli.sh CTGEN_SIM
# Last line: "N passed, N failed"; exit status non-zero on any failure.
set -u
SIM=$1
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
passed=0
failed=0

ok() { passed=$((passed + 1)); }
fail() { failed=$((failed + 1)); echo "FAIL: $*"; }

# expect_status WANT ARGS...: exit status WANT, and for a failure exactly
# one line on stderr and no CSV (nor .part) left behind.
expect_status() {
    want=$1; shift
    rm -f "$TMP/out.csv" "$TMP/out.csv.part"
    "$SIM" "$@" --csv "$TMP/out.csv" >/dev/null 2>"$TMP/err"
    got=$?
    if [ "$got" -ne "$want" ]; then
        fail "[$*] exit $got, want $want: $(cat "$TMP/err")"; return
    fi
    if [ "$want" -ne 0 ]; then
        if [ "$(wc -l <"$TMP/err")" -ne 1 ]; then
            fail "[$*] stderr is not one line: $(cat "$TMP/err")"; return
        fi
        if [ -e "$TMP/out.csv" ] || [ -e "$TMP/out.csv.part" ]; then
            fail "[$*] left an output file"; return
        fi
    fi
    ok
}

# worst_abs_e CSV T_MIN: max |e_i| over rows with t > T_MIN.
worst_abs_e() {
    awk -F, -v tmin="$2" '
        NR == 1 { for (i = 1; i <= NF; ++i) if ($i ~ /^e[0-9]+$/) col[i] = 1; next }
        $1 > tmin { for (i in col) { v = $i < 0 ? -$i : $i; if (v > w) w = v } }
        END { printf "%.6g\n", w }' "$1"
}

# within X LO HI: LO <= X <= HI.
within() { awk -v x="$1" -v lo="$2" -v hi="$3" 'BEGIN { exit !(x >= lo && x <= hi) }'; }

nq=$("$SIM" --help | sed -n "s/.*(\([0-9]*\) joints, \([0-9]*\) runtime parameters).*/\1/p")
np=$("$SIM" --help | sed -n "s/.*(\([0-9]*\) joints, \([0-9]*\) runtime parameters).*/\2/p")

expect_status 0
header="t"
for g in q dq qr e tau; do
    i=1; while [ "$i" -le "$nq" ]; do header="$header,$g$i"; i=$((i + 1)); done
done
if [ "$(head -n 1 "$TMP/out.csv")" = "$header" ]; then ok; else fail "header: $(head -n 1 "$TMP/out.csv")"; fi
if [ "$(wc -l <"$TMP/out.csv")" -eq 5002 ]; then ok; else fail "rows: $(wc -l <"$TMP/out.csv")"; fi
book=$(worst_abs_e "$TMP/out.csv" 0.5)

expect_status 0 --timing continuous
cont=$(worst_abs_e "$TMP/out.csv" 0)
expect_status 0 --timing sampled --sample-period 0.01
sampled=$(worst_abs_e "$TMP/out.csv" 0.5)
echo "worst |e|: book (t > 0.5 s) $book, continuous $cont, sampled Ts = 10 ms (t > 0.5 s) $sampled"
# (h/2) |dqr|max = 0.0005 * 0.1 pi = 1.57e-4 for the book's example.
if within "$book" 1.4e-4 1.8e-4; then ok; else fail "book worst |e| $book not ~1.6e-4"; fi
if within "$cont" 0 1e-9; then ok; else fail "continuous worst |e| $cont not at RK4 level"; fi

expect_status 0 --trajectory quintic --q-end 0.3 --move-time 1 --log-every 10
if [ "$(wc -l <"$TMP/out.csv")" -eq 502 ]; then ok; else fail "log-every rows"; fi
expect_status 0 --q0 0 --q0 0.01          # repeated option: last wins
expect_status 0 --kp=50 --kv=10 --duration=0.1

seventeen=1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17
expect_status 2 --bogus 1
expect_status 2 stray
expect_status 2 --kp
expect_status 2 --kp "$seventeen"
expect_status 2 --kp 1,,2
expect_status 2 --step nan
expect_status 2 --amplitude inf
expect_status 2 --duration 0
expect_status 2 --duration -1
expect_status 2 --duration 1e-5
expect_status 2 --timing fast
expect_status 2 --trajectory line
expect_status 2 --controller nope
expect_status 2 --log-every 0
expect_status 2 --log-every 1.5
expect_status 2 --period 0
expect_status 2 --timing sampled --sample-period 0.0015
expect_status 2 --timing sampled --sample-period 0.0005
expect_status 2 --timing book --sample-period 0.01
expect_status 2 --trajectory quintic --amplitude 0.1
expect_status 2 --q-end 1
if [ "$np" -eq 0 ]; then
    expect_status 2 --plant-p 1
    expect_status 2 --ctrl-p 1
else
    expect_status 2 --plant-p "$seventeen,$seventeen"
fi
expect_status 3 --q0 1e307 --dq0 1e307

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
