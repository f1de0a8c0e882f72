#!/usr/bin/env bash
# Builds the dashboard: installs the npm packages pinned by package-lock.json (npm ci; npm
# install when there is no lock yet), then bundles index.html and src/ into web/dist/.
# Usage: bash web/build.sh     (from anywhere; needs node and npm)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

if [ -f package-lock.json ]; then
  npm ci --no-audit --no-fund --loglevel=error
else
  npm install --no-audit --no-fund --loglevel=error
fi
npx --no-install vite build --logLevel warn
echo "web: built $(pwd)/dist"
