#!/usr/bin/env bash
# End-to-end test of `wetsweep report`: the smoke study is run by a daemon on a temporary
# store, then reported. Checks: report.md with both points in its table and never a NaN (the
# smoke study's fits are degenerate: two points, exact fits), valid non-empty PNGs for every
# image the report shows, CSVs with one row per point and per (point, run), the spec and the
# fit report, plots that redraw from their scripts, the store untouched; bad input (unknown
# study, no --out, missing or foreign database, no gnuplot) refused with a clear message and
# nothing written; a second report into the same directory keeps the user's files.
# usage: report_test.sh WETSWEEP_BINARY SOURCE_DIR
set -uo pipefail
BIN=$(readlink -f "$1")
SRC=$2
T=$(mktemp -d /tmp/wetsweep-report-test.XXXXXX)
DPID=
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
q() { sqlite3 -readonly "$DB" "$1"; }

is_png() {  # non-empty and starts with the PNG signature
  [ -s "$1" ] && [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ]
}

# ---- a finished smoke study
DB=$T/smoke.db
"$BIN" submit "$SRC/studies/smoke.json" --db "$DB" >/dev/null || fail "submit"
"$BIN" serve --db "$DB" --workers 2 --port 0 --web "$T" >"$T/daemon.log" 2>&1 &
DPID=$!
is_complete() { [ "$(q "SELECT status FROM studies WHERE id=1" 2>/dev/null)" = complete ]; }
if wait_for 200 is_complete; then pass "smoke study complete"; else fail "smoke study did not complete"; tail -20 "$T/daemon.log"; fi
kill "$DPID" 2>/dev/null
for _ in $(seq 50); do kill -0 "$DPID" 2>/dev/null || break; sleep 0.1; done
kill -9 "$DPID" 2>/dev/null
wait "$DPID" 2>/dev/null
DPID=

# ---- the report
db_sum=$(sha256sum "$DB" | cut -d' ' -f1)
R=$T/report
"$BIN" report 1 --out "$R" --db "$DB" >"$T/out.txt" 2>"$T/err.txt"
rc=$?
check "report exits 0 (rc $rc: $(head -3 "$T/err.txt"))" test $rc = 0
check "report.md written" test -s "$R/report.md"
check "stdout names the report" grep -q "report.md" "$T/out.txt"
check "store unchanged by the report" test "$(sha256sum "$DB" | cut -d' ' -f1)" = "$db_sum"
MD=$R/report.md

# The table of points: a row per point, starting with its id, L and h.
check "points table header" grep -q '^| point | L | h | E_cb | s_cb | N | F_ex | 95% interval | F_ex L |' "$MD"
while IFS='|' read -r id L h; do
  Lf=$(printf '%g' "$L"); hf=$(printf '%g' "$h")
  check "table row of point $id (L $Lf, h $hf)" grep -qE "^\| $id \| $Lf \| $hf \| " "$MD"
done < <(q "SELECT id, L, h FROM points WHERE study_id=1 ORDER BY idx")
n_rows=$(grep -cE '^\| [0-9]+ \| 8 \| [23] \| 0.375 \| 0.0625 \|' "$MD")
check "exactly the 2 points in the table ($n_rows)" test "$n_rows" = 2
for section in "## Studies" "## Summary" "## Notes" "## Points" "## Fitted constants" "### Naive model" \
  "### Master model" "### Consistency of the naive model" "### Interpretation" "## Collapse" "## Sections" \
  "## F_ex against observation time" "## Where the two criteria disagree" "## Runs" "## Files"; do
  check "section '$section'" grep -qF "$section" "$MD"
done
check "header: version" grep -q "by wetsweep $("$BIN" --version)" "$MD"
check "header: database path" grep -qF "$(readlink -f "$DB")" "$MD"
check "header: command line" grep -qF "wetsweep report 1 --out" "$MD"
check "header: spec collapsible" grep -q "<details><summary>Spec of study 1 (smoke)" "$MD"
check "CPU time stated" grep -q "^- CPU time: [0-9.]* s" "$MD"
check "consistency verdict in words" grep -q "too few points to compare the models" "$MD"
# Degenerate fits: said in words, never a NaN or an infinity printed.
check "exact fit stated" grep -q "exact fit" "$MD"
check "section h fitted" grep -q "### Section (b): h varied" "$MD"
check "master model's message" grep -q "too few points: 2 used for 3 constants" "$MD"
check "no nan or inf in report.md" bash -c "! grep -qiwE 'nan|-?inf(inity)?' '$MD'"
check "F_ex(T) table per point, with the bracket F_arr(T), F_flow(T)" test "$(grep -c '^| T | F_arr(T) \[95%\] | F_flow(T) \[95%\] | F_ex | 95% interval | flowing | arrested | undecided | censored |' "$MD")" = 2
check "survival plot per point" test "$(grep -c '](plots/survival-[0-9]*\.png)' "$MD")" = 2
check "runs per point in details blocks" test "$(grep -c '^<details><summary>Study 1, point' "$MD")" = 2

# Every image the report shows exists and is a PNG; the expected ones are there.
imgs=$(grep -o '](plots/[^)]*\.png)' "$MD" | sed 's/^](//; s/)$//')
n_img=0
for f in $imgs; do
  n_img=$((n_img + 1))
  check "image $f is a valid non-empty PNG" is_png "$R/$f"
done
check "at least 3 images shown ($n_img)" test "$n_img" -ge 3
for f in section-h-1 collapse ey-1; do
  check "$f.png is a PNG" is_png "$R/plots/$f.png"
  check "$f.gp written" test -s "$R/plots/$f.gp"
done
check "no gnuplot errors logged" bash -c "[ ! -s '$R/plots/gnuplot.log' ]"

# The CSVs: one row per point and one per (point, run) link, plus the header.
n_points=$(q "SELECT count(*) FROM points WHERE study_id=1")
n_links=$(q "SELECT count(*) FROM point_runs pr JOIN points p ON p.id = pr.point_id WHERE p.study_id=1")
csv_rows() { python3 -c "import csv,sys; print(sum(1 for _ in csv.reader(open(sys.argv[1]))) - 1)" "$1"; }
check "points.csv has $n_points rows" test "$(csv_rows "$R/points.csv")" = "$n_points"
check "runs.csv has $n_links rows" test "$(csv_rows "$R/runs.csv")" = "$n_links"
check "points.csv F_ex matches the store" python3 - "$R/points.csv" "$DB" <<'EOF'
import csv, sqlite3, sys
rows = {int(r["point_id"]): r for r in csv.DictReader(open(sys.argv[1]))}
db = sqlite3.connect("file:" + sys.argv[2] + "?mode=ro", uri=True)
for pid, L, F, lo, hi in db.execute("SELECT id, L, F_ex, lo, hi FROM points WHERE study_id=1"):
    r = rows[pid]
    assert abs(float(r["F_ex"]) - F) <= 1e-12 * F and abs(float(r["lo"]) - lo) <= 1e-12 * lo, (r, F, lo)
    assert abs(float(r["F_ex_L"]) - L * F) <= 1e-9, r
    assert r["in_fits"] == "true", r
EOF
# One CSV dialect: CRLF line ends, and the report's CSVs start with the API's export columns
# (those before the export's horizon columns, which the report's CSVs do not carry).
check "points.csv lines end in CRLF" python3 -c "
d = open('$R/points.csv', 'rb').read()
assert d.endswith(b'\r\n') and d.count(b'\n') == d.count(b'\r\n'), d[:200]"
api_points_head=$("$BIN" export 1 --csv --db "$DB" | head -1 | tr -d '\r\n')
api_runs_head=$("$BIN" export 1 --csv --runs --db "$DB" | head -1 | tr -d '\r\n')
check "export's points CSV ends with F_ex at each horizon" \
  test "${api_points_head##*,stop_reason,}" = "T1,F_ex_T1,lo_T1,hi_T1,T2,F_ex_T2,lo_T2,hi_T2,T3,F_ex_T3,lo_T3,hi_T3"
check "export's runs CSV ends with the horizon columns" \
  test "${api_runs_head##*,host,}" = "horizon,continued_from,outcome_rho,t_decided_rho"
api_points_head=${api_points_head%%,T1,*}
api_runs_head=${api_runs_head%%,horizon,*}
check "points.csv starts with export.csv's columns" grep -qF "$api_points_head,study_id," "$R/points.csv"
check "runs.csv starts with export.csv's columns" grep -qF "$api_runs_head,study_id," "$R/runs.csv"
check "spec-1.json is the spec as submitted" python3 -c "
import json, sys
assert json.load(open('$R/spec-1.json')) == json.load(open('$SRC/studies/smoke.json'))"
check "fits.json is the fit report" python3 -c "
import json
f = json.load(open('$R/fits.json'))
assert [m['model'] for m in f['models']] == ['naive', 'master'], f['models']
assert [s['varied'] for s in f['sections']] == ['h'], f['sections']"

# A reader can redraw a plot from its script and data alone.
mkdir "$T/redraw"
cp "$R"/plots/section-h-1.gp "$R"/plots/section-h-1.dat "$T/redraw/"
(cd "$T/redraw" && gnuplot section-h-1.gp) 2>"$T/redraw.err"
check "section plot redraws from its script ($(head -2 "$T/redraw.err"))" is_png "$T/redraw/section-h-1.png"

# ---- a second report into the same directory: the user's files stay, the report is rewritten
echo "mine" >"$R/notes.txt"
echo "mine" >"$R/plots/mine.dat"
"$BIN" report 1 --out "$R" --db "$DB" >/dev/null 2>"$T/err2.txt"
rc=$?
check "second report exits 0 (rc $rc $(head -2 "$T/err2.txt"))" test $rc = 0
check "user files kept" bash -c "[ \"\$(cat '$R/notes.txt')\" = mine ] && [ \"\$(cat '$R/plots/mine.dat')\" = mine ]"
check "report-files.txt lists only the report's files" bash -c "! grep -qE 'notes.txt|mine.dat' '$R/report-files.txt'"
check "report rewritten" is_png "$R/plots/collapse.png"

# ---- bad input: exit != 0, a clear message, nothing written
"$BIN" report 99 --out "$T/bad" --db "$DB" 2>"$T/e1.txt"
rc=$?
check "unknown study: exit 2 (rc $rc)" test $rc = 2
check "unknown study: message ($(head -1 "$T/e1.txt"))" grep -q "no study 99" "$T/e1.txt"
check "unknown study: nothing written" test ! -e "$T/bad"
"$BIN" report 1 99 --out "$T/bad" --db "$DB" 2>"$T/e1b.txt"
rc=$?
check "one unknown id among good ones refused (rc $rc)" bash -c "[ $rc = 2 ] && grep -q 'no study 99' '$T/e1b.txt' && [ ! -e '$T/bad' ]"
"$BIN" report 1 --db "$DB" 2>"$T/e2.txt"
rc=$?
check "no --out: exit 2 (rc $rc)" test $rc = 2
check "no --out: message ($(head -1 "$T/e2.txt"))" grep -q -- "--out" "$T/e2.txt"
"$BIN" report abc --out "$T/bad" --db "$DB" 2>"$T/e3.txt"
rc=$?
check "bad id refused (rc $rc): $(head -1 "$T/e3.txt")" bash -c "[ $rc = 2 ] && grep -q 'positive integer' '$T/e3.txt' && [ ! -e '$T/bad' ]"
"$BIN" report 1 --out "$T/bad" --db "$T/missing.db" 2>"$T/e4.txt"
rc=$?
check "missing database: exit 2 (rc $rc)" test $rc = 2
check "missing database: message ($(head -1 "$T/e4.txt"))" grep -q "does not exist" "$T/e4.txt"
check "missing database: nothing written, not created" bash -c "[ ! -e '$T/bad' ] && [ ! -e '$T/missing.db' ]"
echo "not a database at all, just text" >"$T/junk.db"
"$BIN" report 1 --out "$T/bad" --db "$T/junk.db" 2>"$T/e5.txt"
rc=$?
check "foreign file refused (rc $rc: $(head -1 "$T/e5.txt"))" bash -c "[ $rc != 0 ] && grep -q 'junk.db' '$T/e5.txt'"
check "foreign file: nothing written, file untouched" bash -c "[ ! -e '$T/bad' ] && grep -q 'just text' '$T/junk.db'"
echo "x" >"$T/afile"
"$BIN" report 1 --out "$T/afile" --db "$DB" 2>"$T/e6.txt"
rc=$?
check "--out on a file refused (rc $rc): $(head -1 "$T/e6.txt")" bash -c "[ $rc = 2 ] && [ \"\$(cat '$T/afile')\" = x ]"
# No gnuplot on the PATH: a clear error before anything is written.
mkdir -p "$T/nobin"
env PATH="$T/nobin" "$BIN" report 1 --out "$T/bad" --db "$DB" 2>"$T/e7.txt"
rc=$?
check "no gnuplot: exit 1 (rc $rc)" test $rc = 1
check "no gnuplot: message ($(head -1 "$T/e7.txt"))" grep -q "gnuplot not found" "$T/e7.txt"
check "no gnuplot: nothing written" test ! -e "$T/bad"

# A study with the location prior (protocol.location_prior "study"): the report says, per
# point, which were the pilots and where the study's prediction put the others, and how far each
# landed from it (about 12 s on 2 workers).
LDB=$T/lprior.db
cat >"$T/lprior.json" <<'JSON'
{"name": "lprior", "grid": {"L": 6, "h": [2, 2.5, 3]},
 "protocol": {"t_max": 60, "tolerance": 0.08, "batch": 2, "seed": 11, "cpu_budget_s": 0, "max_runs": 30,
              "location_prior": "study"}}
JSON
"$BIN" submit "$T/lprior.json" --db "$LDB" >/dev/null || fail "submit the location-prior study"
"$BIN" serve --db "$LDB" --workers 2 --port 0 --web "$T" >"$T/lprior-daemon.log" 2>&1 &
DPID=$!
lprior_complete() { [ "$(sqlite3 -readonly "$LDB" "SELECT status FROM studies WHERE id=1" 2>/dev/null)" = complete ]; }
if wait_for 200 lprior_complete; then pass "location-prior study complete"; else fail "location-prior study did not complete"; fi
kill "$DPID" 2>/dev/null
wait "$DPID" 2>/dev/null
DPID=
"$BIN" report 1 --out "$T/lprior-report" --db "$LDB" >/dev/null 2>"$T/e8.txt" || fail "location-prior report ($(head -1 "$T/e8.txt"))"
LMD=$T/lprior-report/report.md
check "location prior: the two pilots say so" test "$(grep -c "A pilot of the study's location prior" "$LMD")" = 2
check "location prior: the third point says its prediction and how far it landed" \
  grep -Eq "Started from the study's location prior: F_ex L = [0-9.]+ predicted \(\+-[0-9.]+%, section:h, from 2 points\); the point measured [0-9.]+, -?[0-9.]+% from it\." "$LMD"
check "convergence: one sentence per point measuring F_arr(T), the drift or why not checked" \
  test "$(grep -cE '^Convergence: (the horizon doubled to T = [0-9.]+ \(F_arr\([0-9.]+\) drifted [-+][0-9.]+% by [0-9.]+.*; at T = [0-9.]+, )?(F_arr\(2T\) / F_arr\(T\) - 1 = [-+][0-9.]+% on the same runs \(F_arr\(T\) = [0-9.e-]+ without those not watched through 2T\), (within|more than) half the tolerance \(4%\): (converged|NOT converged)|not checked)' "$LMD")" = 3
# The points table names the horizon each point's F_ex is read at: t_max (60), or the one its
# convergence sentence says the horizon doubled to.
table_T=$(grep -oE 'F_ex is F_arr\(T = [0-9.]+\)' "$LMD" | sed -E 's/.*= ([0-9.]+)\)/\1/' | tr '\n' ' ')
conv_T=$(grep -E '^Convergence:' "$LMD" | sed -E 's/^Convergence: the horizon doubled to T = ([0-9.]+) .*/\1/; t; s/.*/60/' | tr '\n' ' ')
check "points table: F_ex read at each point's working horizon ($table_T against $conv_T)" test "$table_T" = "$conv_T"
check "convergence: none for the smoke study, which measures the verdicts" bash -c "! grep -q '^Convergence:' '$MD'"
check "location prior: nothing said of the smoke study, which has none" bash -c "[ -s '$MD' ] && ! grep -q 'location prior' '$MD'"

echo "$fails failures"
[ "$fails" = 0 ]
