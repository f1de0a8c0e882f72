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
free_port() {  # a TCP port free on loopback now
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()'
}
# What a report says apart from when, by which command line and from which file it was made.
report_body() { grep -vE '^- (Generated|Database|Command): ' "$1"; }
