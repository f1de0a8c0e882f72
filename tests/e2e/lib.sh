# Helpers shared by the shell tests (sourced): results counted in $fails, and polling.
fails=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
check() {  # check NAME COMMAND...: pass or fail NAME by COMMAND's exit status
  local name=$1; shift
  if "$@"; then pass "$name"; else fail "$name"; fi
}
wait_for() {  # wait_for TIMEOUT_S COMMAND...: until COMMAND succeeds; 1 after the timeout
  local deadline=$((SECONDS + $1))
  shift
  until "$@"; do
    [ $SECONDS -ge $deadline ] && return 1
    sleep 0.2
  done
}
