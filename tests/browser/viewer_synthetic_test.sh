#!/usr/bin/env bash
# The viewer on a synthetic replay (no simulator involved): builds the page from the template and
# runs replay_test.mjs on it.   viewer_synthetic_test.sh NODE TEMPLATE.html WORK_DIR
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
node=$1 template=$2 work=$3
mkdir -p "$work"
read -r frames ball < <("$node" "$here/synthetic_replay.mjs" "$work/synthetic.json" 20)
"$node" "$here/make_page.mjs" "$template" "$work/synthetic.json" "$work/synthetic.html"
exec "$node" "$here/replay_test.mjs" "$work/synthetic.html" --frames "$frames" --ball="$ball" \
  --screenshot "$work/synthetic.png" --play-seconds 1 --event kidnapped --event filter_reset \
  --event relocalised --estimate 'pose filter' --estimate 'ball memory:mean' --decision-text target_x_m
