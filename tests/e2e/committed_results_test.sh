#!/usr/bin/env bash
# The committed results reproduce: every archive of studies/results/archives/manifest.tsv
# (or chain "base.wsa+continuation.wsa+...", imported in that order) imported into an empty
# store gives its committed report again (report.md apart from its
# time, database and command lines; every committed text file the report wrote, byte for byte;
# the plots' .dat files, which are not committed (studies/results/.gitignore), are made again;
# the PNG renderings are left out, they depend on gnuplot's fonts), and, for an archive of finished
# studies, the API's fit over the same studies (GET /api/fit?studies=...) is the report's
# fits.json key for key.
# usage: committed_results_test.sh WETSWEEP_BINARY SOURCE_DIR
set -uo pipefail
BIN=$(readlink -f "$1")
SRC=$2
T=$(mktemp -d /tmp/wetsweep-committed-test.XXXXXX)
DPID=
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
fit_is_report() { jq -e --slurpfile r "$2" '. as $a | $r[0] | to_entries | all(.value == $a[.key])' "$1" >/dev/null; }

n=0
while IFS=$'\t' read -r archive folder ids; do
  case "$archive" in ''|'#'*) continue ;; esac
  n=$((n + 1))
  db=$T/$n.db out=$T/report-$n want=$SRC/studies/results/$folder
  imported=yes
  IFS=+ read -ra chain <<<"$archive"
  for part in "${chain[@]}"; do
    if ! "$BIN" import "$SRC/studies/results/archives/$part" --db "$db" >"$T/import-$n.json" 2>"$T/err.txt"; then
      fail "$archive: import of $part ($(head -2 "$T/err.txt"))"; imported=; break
    fi
  done
  [ -n "$imported" ] || continue
  # shellcheck disable=SC2086
  "$BIN" report ${ids//,/ } --out "$out" --db "$db" >/dev/null 2>"$T/err.txt" || { fail "$archive: report ($(head -2 "$T/err.txt"))"; continue; }
  check "$archive: report.md as committed in $folder" cmp -s <(report_body "$want/report.md") <(report_body "$out/report.md")
  cmp -s <(report_body "$want/report.md") <(report_body "$out/report.md") || diff <(report_body "$want/report.md") <(report_body "$out/report.md") | head -20
  bad= missing=
  while read -r f; do
    case "$f" in '#'*|*.png|report.md|report-files.txt) continue ;; esac
    if [ ! -e "$want/$f" ]; then
      # Not committed (studies/results/.gitignore: the plots' .dat files): made again here.
      case "$f" in *.dat) [ -e "$out/$f" ] || missing="$missing $f"; continue ;; esac
    fi
    cmp -s "$want/$f" "$out/$f" || bad="$bad $f"
  done <"$want/report-files.txt"
  check "$archive: every committed text file of the report as committed${bad:+ (differ:$bad)}" test -z "$bad"
  check "$archive: the plots' data, not committed, made again${missing:+ (missing:$missing)}" test -z "$missing"
  pending=$(sqlite3 -readonly "$db" "SELECT count(*) FROM runs WHERE status != 'done'")
  if [ "$pending" != 0 ]; then
    # A snapshot of studies still running: a daemon on it would start their queued runs, so the
    # API's fit is not asked here (server_tests' FitOverAMasterAndItsSectionsIsTheReports checks
    # the API against the report on the same rows).
    pass "$archive: a snapshot with $pending runs still queued; no daemon started on it"
    continue
  fi
  port=$(free_port)
  "$BIN" serve --db "$db" --workers 1 --port "$port" --web "$T" >>"$T/daemon.log" 2>&1 &
  DPID=$!
  if wait_for 30 curl -sf -o /dev/null "http://127.0.0.1:$port/healthz"; then
    curl -s "http://127.0.0.1:$port/api/fit?studies=$ids" >"$T/fit-$n.json"
    check "$archive: GET /api/fit is the report's fits.json key for key" fit_is_report "$T/fit-$n.json" "$want/fits.json"
  else
    fail "$archive: the daemon did not answer"
  fi
  kill -9 "$DPID" 2>/dev/null; wait "$DPID" 2>/dev/null; DPID=
done <"$SRC/studies/results/archives/manifest.tsv"
check "the manifest lists at least one archive" test $n -gt 0
echo "$fails failure(s)"
[ $fails = 0 ]
