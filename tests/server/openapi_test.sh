#!/usr/bin/env bash
# The API against server/openapi.json on a real daemon (tests/server/openapi_test.py):
#   bash tests/server/openapi_test.sh WETSWEEP_BINARY SOURCE_DIR
# Runs it with the first python3 that has jsonschema: the one on PATH, else Debian's
# /usr/bin/python3 with python3-jsonschema (scripts/setup.sh installs it).
set -euo pipefail
for py in python3 /usr/bin/python3; do
  if command -v "$py" >/dev/null 2>&1 && "$py" -c 'import jsonschema' 2>/dev/null; then
    exec "$py" "$(dirname "${BASH_SOURCE[0]}")/openapi_test.py" "$@"
  fi
done
echo "openapi_test: no python3 with jsonschema (bash scripts/setup.sh installs python3-jsonschema)" >&2
exit 1
