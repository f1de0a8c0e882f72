#!/usr/bin/env bash
# The .deb end to end: cpack builds it; its control fields, files, unit and man page are
# checked; it is unpacked into a temporary root (dpkg -x; with CI=true as root and no wetsweep
# installed: dpkg -i, removed again with dpkg --purge at the end); the installed daemon is
# started without systemd as the unit starts it (its ExecStart, the settings file, a temporary
# state directory for %S, as nobody when run as root), serves the installed page at / and takes the smoke study over the
# API with a token; SIGTERM with a run in flight stops it with exit code 0 and an intact
# store, and started again it resumes that run from its checkpoint and completes the study.
# usage: package_test.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
SRC=$(cd "$1" && pwd)
BUILD=$(cd "$2" && pwd)
WEB=$SRC/web
T=$(mktemp -d "${TMPDIR:-/tmp}/wetsweep-package-test.XXXXXX")
DPID=
INSTALLED_BY_TEST=0
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null
  if [ "$INSTALLED_BY_TEST" = 1 ]; then
    dpkg --purge wetsweep >/dev/null 2>&1 || echo "FAIL: dpkg --purge wetsweep failed: remove it by hand"
  fi
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
say() { echo "package: $*"; }
die() { fail "$*"; echo "package: $fails check(s) failed"; exit 1; }

for tool in cpack dpkg-deb curl sqlite3 man help2man python3; do
  command -v "$tool" >/dev/null 2>&1 || die "$tool is not installed (bash scripts/setup.sh installs it)"
done
[ -f "$BUILD/CPackConfig.cmake" ] || die "no $BUILD/CPackConfig.cmake (configure the build first)"
[ -f "$BUILD/wetsweep.1.gz" ] || die "no man page in $BUILD (the build makes it with help2man)"

# ---- the web page, built when missing or older than its sources (as web_e2e does) ----
newest_source=$(find "$WEB/src" "$WEB/index.html" "$WEB/package.json" "$WEB/package-lock.json" \
  "$WEB/vite.config.js" "$SRC/studies" -maxdepth 2 -type f -printf '%T@\n' 2>/dev/null | sort -n | tail -1)
built=$(stat -c '%Y' "$WEB/dist/index.html" 2>/dev/null || echo 0)
if [ ! -f "$WEB/dist/index.html" ] || [ "${newest_source%.*}" -gt "$built" ]; then
  say "building the web page (web/build.sh)"
  bash "$WEB/build.sh" >"$T/web-build.log" 2>&1 || { cat "$T/web-build.log"; die "web/build.sh failed"; }
fi

# ---- the .deb ----
t0=$SECONDS
(cd "$T" && cpack --config "$BUILD/CPackConfig.cmake" -B "$T/pkg") >"$T/cpack.log" 2>&1 ||
  { tail -30 "$T/cpack.log"; die "cpack failed"; }
DEB=$(ls "$T"/pkg/wetsweep_*.deb 2>/dev/null | head -1)
[ -f "$DEB" ] || { tail -30 "$T/cpack.log"; die "cpack made no wetsweep_*.deb"; }
pass "cpack built $(basename "$DEB") ($(du -k "$DEB" | cut -f1) kB) in $((SECONDS - t0)) s"
field() { dpkg-deb -f "$DEB" "$1"; }
check "package name wetsweep" [ "$(field Package)" = wetsweep ]
depends=$(field Depends)
for lib in libsqlite3-0 libspdlog1 libcpp-httplib libstdc++6; do
  check "Depends names $lib ($depends)" grep -q "$lib" <<<"$depends"
done
check "maintainer field" grep -q '<.*@.*>' <<<"$(field Maintainer)"
check "a description" [ "$(field Description | wc -l)" -ge 3 ]
check "/etc/default/wetsweep is a conffile" grep -qx /etc/default/wetsweep <<<"$(dpkg-deb -I "$DEB" conffiles)"

# ---- into a root: dpkg -i in CI (as root, when not already installed), else dpkg -x ----
if [ "${CI:-}" = true ] && [ "$(id -u)" -eq 0 ] && ! dpkg-query -W wetsweep >/dev/null 2>&1; then
  dpkg -i "$DEB" >"$T/dpkg.log" 2>&1 || { cat "$T/dpkg.log"; die "dpkg -i failed"; }
  INSTALLED_BY_TEST=1
  ROOT=
  pass "installed with dpkg -i"
else
  ROOT=$T/root
  dpkg -x "$DEB" "$ROOT" || die "dpkg -x failed"
  pass "unpacked with dpkg -x into $ROOT"
fi
BIN=$ROOT/usr/bin/wetsweep
SHARE=$ROOT/usr/share/wetsweep
UNIT=$ROOT/usr/lib/systemd/system/wetsweep.service
DEFAULTS=$ROOT/etc/default/wetsweep
MAN=$ROOT/usr/share/man/man1/wetsweep.1.gz
for f in "$BIN" "$SHARE/web/index.html" "$SHARE/studies/smoke.json" "$SHARE/studies/SPEC.md" \
  "$SHARE/studies/study.schema.json" "$UNIT" "$DEFAULTS" "$MAN"; do
  check "installed: ${f#"$ROOT"}" [ -s "$f" ]
done
[ -x "$BIN" ] && [ -f "$UNIT" ] && [ -f "$DEFAULTS" ] || die "the package lacks its binary, unit or settings"
check "the settings file (it may hold the token) is not world-readable" [ "$(stat -c '%a' "$DEFAULTS")" = 600 ]
check "installed binary runs: --version is $(field Version)" [ "$("$BIN" --version)" = "$(field Version)" ]

# ---- the unit ----
for line in Restart=on-failure StateDirectory=wetsweep KillMode=mixed EnvironmentFile=-/etc/default/wetsweep; do
  check "unit has $line" grep -qx "$line" "$UNIT"
done
check "unit logs to the journal (no StandardOutput/StandardError elsewhere)" bash -c "! grep -q '^Standard\\(Output\\|Error\\)=' '$UNIT'"
exec_start=$(sed -n 's/^ExecStart=//p' "$UNIT")
check "ExecStart runs the installed binary: $exec_start" [ "${exec_start%% *}" = /usr/bin/wetsweep ]
if command -v systemd-analyze >/dev/null 2>&1; then
  # systemd's own reading of the unit (no systemd needs to run): any complaint is printed.
  mkdir -p "$T/unit"
  sed "s|/usr/bin/wetsweep|$BIN|" "$UNIT" >"$T/unit/wetsweep.service"
  verify=$(systemd-analyze verify --man=no "$T/unit/wetsweep.service" 2>&1)
  check "systemd-analyze verify has nothing to say${verify:+: $verify}" [ -z "$verify" ]
fi

# ---- the man page ----
manout=$(MANWIDTH=100 man -l -P cat "$MAN" 2>"$T/man.err")
man_rc=$?
check "man -l renders the page (exit $man_rc, $(wc -l <<<"$manout") lines)" [ "$man_rc" = 0 ] && [ -n "$manout" ]
for s in $("$BIN" --help 2>&1 | sed -n -E 's/^  (wetsweep )?([a-z][a-z0-9-]*)( .*)?$/\2/p' | grep -vx wetsweep | sort -u); do
  check "man page has a section for 'wetsweep $s'" grep -q "^ *wetsweep $s\$" <<<"$manout"
done
check "man page tells where the store and the settings are" \
  bash -c 'grep -q /var/lib/wetsweep <<<"$1" && grep -q /etc/default/wetsweep <<<"$1"' _ "$manout"

# ---- the daemon as the unit starts it, without systemd ----
STATE=$T/state   # systemd's %S (/var/lib); StateDirectory=wetsweep makes %S/wetsweep
mkdir -p "$STATE/wetsweep"
# As root, the daemon runs as nobody, as the unit's DynamicUser= would run it: unprivileged,
# owning its state directory alone.
AS_USER=()
if [ "$(id -u)" -eq 0 ] && command -v setpriv >/dev/null 2>&1 && id nobody >/dev/null 2>&1; then
  chmod 755 "$T"
  chown -R nobody "$STATE"
  AS_USER=(setpriv --reuid=nobody --regid="$(id -g nobody)" --clear-groups)
fi
DB=$STATE/wetsweep/wetsweep.db
TOKEN=package-test-token
# The settings as an operator writes them: the installed file, with token, port and options.
cp "$DEFAULTS" "$T/settings"
printf '%s\n' "WETSWEEP_TOKEN=$TOKEN" "WETSWEEP_PORT=0" 'WETSWEEP_OPTIONS="--workers 2 --checkpoint-every 0.05"' >>"$T/settings"
start_daemon() {  # -> DPID, PORT; the log goes to $T/daemon.log as the journal would get it
  local n0
  n0=$(grep -c 'serving' "$T/daemon.log" 2>/dev/null)
  (
    set -a
    WETSWEEP_HOST=127.0.0.1 WETSWEEP_PORT=8080   # the unit's Environment=
    . "$T/settings"                                 # its EnvironmentFile=
    set +a
    cmd=${exec_start//%S/$STATE}
    eval "set -- $cmd"
    bin=$1
    shift
    cd "$STATE" && exec "${AS_USER[@]}" env -i PATH=/usr/bin:/bin WETSWEEP_TOKEN="$WETSWEEP_TOKEN" "$ROOT$bin" "$@"
  ) >>"$T/daemon.log" 2>&1 &
  DPID=$!
  PORT=
  wait_for 30 bash -c "[ \$(grep -c serving '$T/daemon.log') -gt ${n0:-0} ]" ||
    { tail -20 "$T/daemon.log"; die "the installed daemon did not start"; }
  PORT=$(grep -o 'on http://127.0.0.1:[0-9]*' "$T/daemon.log" | tail -1 | sed 's/.*://')
}
api() { curl -s -H "Authorization: Bearer $TOKEN" "$@"; }
q() { sqlite3 -readonly "$DB" "$1" 2>/dev/null; }
stop_daemon() {  # SIGTERM; -> RC
  kill -TERM "$DPID"
  local i
  for i in $(seq 300); do kill -0 "$DPID" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$DPID" 2>/dev/null; then fail "daemon still running 30 s after SIGTERM"; kill -9 "$DPID"; fi
  wait "$DPID"
  RC=$?
  DPID=
}

: >"$T/daemon.log"
touch "$T/started"
start_daemon
[ ${#AS_USER[@]} -gt 0 ] && check "the daemon runs as nobody" [ "$(ps -o user= -p "$DPID" | tr -d ' ')" = nobody ]
base=http://127.0.0.1:$PORT
check "installed daemon answers /healthz on port $PORT" api -f "$base/healthz" -o /dev/null
check "it runs on the state directory's store" [ -f "$DB" ]
web_expected=$(readlink -f "$SHARE/web")
web_used=$(sed -n 's/.*web page from //p' "$T/daemon.log" | tail -1)
check "it serves the installed page ($web_used)" [ "$(readlink -f "$web_used")" = "$web_expected" ]
check "GET / is the installed index.html" cmp -s <(api "$base/") "$SHARE/web/index.html"
asset=$(grep -o 'assets/[^"]*\.js' "$SHARE/web/index.html" | head -1)
check "the page's script $asset is served" [ "$(api -o /dev/null -w '%{http_code}' "$base/$asset")" = 200 ]
check "the token from the settings file is required (401 without it)" \
  [ "$(curl -s -o /dev/null -w '%{http_code}' "$base/api/studies")" = 401 ]
code=$(api -o "$T/submit.json" -w '%{http_code}' -X POST -H 'Content-Type: application/json' \
  --data-binary @"$SHARE/studies/smoke.json" "$base/api/studies")
check "the installed smoke spec is accepted by POST /api/studies ($code)" [ "$code" = 201 ] || [ "$code" = 200 ]
SID=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["id"])' "$T/submit.json" 2>/dev/null)
[ -n "$SID" ] || { cat "$T/submit.json"; die "no study id in the answer"; }

# SIGTERM while a run is in flight with a checkpoint (a smoke run lasts about a second; try a
# few times), then the same checks after each stop.
running_with_checkpoint() {
  local d
  for d in $(q "SELECT dir FROM runs WHERE status='running'"); do [ -s "$d/checkpoint.bin" ] && return 0; done
  return 1
}
caught=
for attempt in 1 2 3 4 5; do
  wait_for 60 running_with_checkpoint || break
  children=$(pgrep -P "$DPID" | tr '\n' ' ')
  last_event=$(q 'SELECT max(id) FROM events')
  stop_daemon
  check "SIGTERM: exit code 0 (attempt $attempt)" [ "$RC" = 0 ]
  check "store passes PRAGMA integrity_check" [ "$(q 'PRAGMA integrity_check')" = ok ]
  check "last event is daemon_stopped" [ "$(q 'SELECT kind FROM events ORDER BY id DESC LIMIT 1')" = daemon_stopped ]
  left=
  for c in $children; do kill -0 "$c" 2>/dev/null && left="$left $c"; done
  check "no child left running after the stop (had: ${children:-none})" [ -z "$left" ]
  check "no run is left recorded as running after the stop" [ "$(q "SELECT count(*) FROM runs WHERE status='running'")" = 0 ]
  # A run the stop cut short is queued again, with its checkpoint, to be resumed.
  caught=
  for id in $(q "SELECT run_id FROM events WHERE id > $last_event AND kind='run_requeued' AND message LIKE 'the daemon stopped%'"); do
    [ "$(q "SELECT status FROM runs WHERE id=$id")" = queued ] &&
      [ -s "$(q "SELECT dir FROM runs WHERE id=$id")/checkpoint.bin" ] && caught=$id && break
  done
  booked=$( [ -n "$caught" ] && q "SELECT cpu_s FROM runs WHERE id=$caught")
  start_daemon
  base=http://127.0.0.1:$PORT
  if [ -n "$caught" ]; then
    resumed() { grep -q "run $caught .*started (resumed from its checkpoint)" "$T/daemon.log"; }
    wait_for 30 resumed && break
    say "run $caught was not resumed; again"
    caught=
  else
    say "no run with a checkpoint was in flight at the stop; again"
  fi
done
if [ -n "$caught" ]; then
  pass "run $caught, in flight at SIGTERM, resumed from its checkpoint after the restart"
  check "the CPU of its attempts until the stop is booked ($booked s)" python3 -c "import sys; sys.exit(not float('$booked') > 0)"
  check "the stop did not count as a failed attempt of any run" \
    [ "$(q "SELECT count(*) FROM events WHERE kind='run_requeued' AND message LIKE 'killed%'")" = 0 ]
  check "nor as a failure" [ "$(q "SELECT failures FROM runs WHERE id=$caught")" = 0 ]
else
  fail "no run was in flight with a checkpoint at any of the SIGTERMs"
fi

is_complete() { [ "$(api "$base/api/studies/$SID" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])' 2>/dev/null)" = complete ]; }
if wait_for 150 is_complete; then
  pass "smoke study $SID complete ($(q "SELECT count(*) FROM runs WHERE status='done'") runs) through the installed daemon"
else
  fail "smoke study not complete after 150 s: $(q 'SELECT idx, status, runs FROM points' | tr '\n' ' ')"
  tail -20 "$T/daemon.log"
fi
stop_daemon
check "final SIGTERM: exit code 0" [ "$RC" = 0 ]
check "store passes PRAGMA integrity_check at the end" [ "$(q 'PRAGMA integrity_check')" = ok ]
if [ -n "$ROOT" ]; then
  written=$(find "$ROOT" -newer "$T/started" 2>/dev/null | head -5)
  check "nothing written into the installed tree${written:+: $written}" [ -z "$written" ]
fi

if [ "$INSTALLED_BY_TEST" = 1 ]; then
  dpkg --purge wetsweep >/dev/null 2>&1
  check "dpkg --purge removed the package" bash -c '! dpkg-query -W wetsweep >/dev/null 2>&1'
  check "no installed binary left" [ ! -e /usr/bin/wetsweep ]
  INSTALLED_BY_TEST=0
fi

if [ "$fails" -gt 0 ]; then
  echo "package: $fails check(s) failed; daemon log:"
  tail -40 "$T/daemon.log"
  exit 1
fi
echo "package: all checks passed in $SECONDS s"
