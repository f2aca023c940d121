#!/usr/bin/env bash
# Demo of cdpr_monitor: simulated winches -> certifier -> recorded bag, on the paper's case.
#
#   scripts/demo.sh [DURATION_S] [extra bringup options...]
#
# Sets the environment up (scripts/setup.sh), then runs `bringup` (winch_sim, certifier and
# recorder in one process, over loopback DDS) for DURATION_S simulated seconds (default 0.2:
# four configuration changes), as fast as the certifier keeps up (flow control). The bag goes
# to bags/demo_<timestamp>/ (rosbag2 layout, MCAP). Prints the lag figures and the
# configuration-change table as the certifier published it on configuration_change.
set -euo pipefail

case "${1:-}" in
  -h|--help) sed -n '2,10p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
esac

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$REPO/scripts/setup.sh"

duration="${1:-0.2}"
shift || true
bag="$REPO/bags/demo_$(date +%Y%m%d_%H%M%S)"
mkdir -p "$REPO/bags"

# isolated DDS domain on loopback, so that the demo does not talk to other ROS 2 processes
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( 101 + $$ % 100 ))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_LOCALHOST_ONLY

echo
echo "[demo] bringup: paper case (CoGiRo, 1 m circle), ${duration} s simulated, bag ${bag#"$REPO"/}"
echo "[demo] \$ .venv/bin/cdpr-run bringup --duration $duration --bag ${bag#"$REPO"/} $*"
t0=$(date +%s.%N)
"$REPO/.venv/bin/cdpr-run" bringup --duration "$duration" --bag "$bag" --timeout 600 "$@" \
  --ros-args --log-level warn
t1=$(date +%s.%N)
awk -v a="$t0" -v b="$t1" 'BEGIN { printf "\n[demo] bringup took %.1f s wall\n", b-a }'
echo "[demo] bag contents (read back with rosbags):"
(
  set +u
  # shellcheck disable=SC1091
  . "$REPO/.venv/bin/cdpr-env"
  set -u
  python - "$bag" <<'PY'
import sys
from collections import Counter

from cdpr_monitor import bagio

msgs = bagio.read_rosbags(sys.argv[1])
for topic, n in sorted(Counter(t for t, _, _ in msgs).items()):
    print(f"  {topic:24s} {n:6d}")
PY
)
