#!/usr/bin/env bash
# Writes the man page wetsweep.1 from the binary's own help text, with help2man: the overview
# (`wetsweep --help`), then a section per subcommand from `wetsweep SUB --help`, then the
# installed files (manpage.h2m). A subcommand whose --help fails gets its usage lines from the
# overview instead, so the page is made from whatever the binary answers today.
# usage: make_manpage.sh WETSWEEP_BINARY OUT.1
set -euo pipefail
BIN=$(readlink -f "$1")
OUT=$(readlink -f "$(dirname "$2")")/$(basename "$2")
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
command -v help2man >/dev/null || { echo "make_manpage: help2man is not installed (bash scripts/setup.sh)" >&2; exit 1; }

tmp=$(mktemp -d "${TMPDIR:-/tmp}/wetsweep-man.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
# In an empty directory: a subcommand that took --help for an argument creates nothing here.
cd "$tmp"

roff_block() {  # text on stdin -> a no-fill roff block (backslashes and leading dots escaped)
  echo ".nf"
  sed -e 's/\\/\\e/g' -e "s/^\([.']\)/\\\\\&\1/"
  echo ".fi"
}

overview=$(timeout 10 "$BIN" --help 2>&1) || true
# Subcommands: "  wetsweep NAME ..." usage lines, or "  NAME  summary" lines of a command list.
subs=$(printf '%s\n' "$overview" | sed -n -E 's/^  (wetsweep )?([a-z][a-z0-9-]*)( .*)?$/\2/p' | grep -vx wetsweep | awk '!seen[$0]++')

{
  # The overview as printed (help2man's own reading of it would run its lines together).
  echo "[=DESCRIPTION]"
  printf '%s\n' "$overview" | roff_block
  echo "[COMMANDS]"
  for s in $subs; do
    if help=$(timeout 10 "$BIN" "$s" --help 2>&1 </dev/null) && [ -n "$help" ]; then :; else
      help=$(printf '%s\n' "$overview" | awk -v s="$s" '
        $0 ~ "^  wetsweep " s "( |$)" { on = 1; print; next }
        on && /^   +/ { print; next }
        { on = 0 }')
    fi
    [ -n "$help" ] || continue
    echo ".SS wetsweep $s"
    printf '%s\n' "$help" | roff_block
  done
  cat "$HERE/manpage.h2m"
} >"$tmp/extra.h2m"

help2man --no-info --no-discard-stderr --section=1 \
  --name="parameter sweeps and phase boundaries of sheared wet granular matter" \
  --include="$tmp/extra.h2m" --output="$OUT.tmp" "$BIN"
mv "$OUT.tmp" "$OUT"
