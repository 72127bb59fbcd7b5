#!/usr/bin/env bash
# Where the browser tests' driver (puppeteer-core, pinned by package-lock.json) lives: a cache
# folder outside the checkout, named by the lock file's hash, so every checkout and every test run
# reuses one install and a changed lock gets a fresh one.
#   driver.sh           prints the folder (HEADSTART_BROWSER_DRIVER overrides it)
#   driver.sh install   installs into it with npm ci unless it is there already
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
lock="$here/package-lock.json"
hash=$(sha256sum "$lock" | cut -c1-16)
dir="${HEADSTART_BROWSER_DRIVER:-${XDG_CACHE_HOME:-$HOME/.cache}/headstart/browser-driver-$hash}"
if [ "${1:-}" != install ]; then
  echo "$dir"
  exit 0
fi
if [ -f "$dir/node_modules/puppeteer-core/package.json" ]; then exit 0; fi
mkdir -p "$(dirname "$dir")"
tmp=$(mktemp -d "$dir.tmp-XXXXXX")
trap 'rm -rf "$tmp"' EXIT
cp "$here/package.json" "$lock" "$tmp/"
echo "headstart: installing the browser-test driver into $dir (npm ci)" >&2
(cd "$tmp" && npm ci --no-audit --no-fund --loglevel=error)
# Renamed into place whole, so an interrupted install leaves nothing half-made behind.
rm -rf "$dir"
mv "$tmp" "$dir"
trap - EXIT
