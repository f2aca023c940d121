#!/usr/bin/env bash
# Speed benchmarks (python -m cdpr_tools.benchmarks): one table with
#   (a) the offline certifier on the paper's 20 s circle (cdpr-monitor bench --json, own process),
#   (b) the node suite over loopback DDS, winch_sim at 1 kHz real time + certifier + recorder:
#       end-to-end latency WinchState -> CableState, certifier lag, dropped segments, bag losses,
#   (c) a recorder load test (publishing as fast as possible for a few seconds),
#   (d) cost vs number of cables (6, 7, 8, 12) and vs trajectory length (1, 5, 20 s),
#   (e) the paper case held at rest (the 20 s circle, then still),
#   (f) hostile segments (worst time per segment at the work bound),
#   (g) the paper's circle with gain 60 1/s (params/case_paper_high_gain.yaml: 5-cable stretches, II-E),
#   (h) Tracker.acquire time by cable count (the (d) cases, at their start),
#   (i) measured inputs: the circle from bounded segments (--bounds), kernel cost exact vs bounded.
# Benchmarks print figures; nothing here is a pass/fail test. About 3-5 minutes on 2 cores.
# Extra arguments go to python -m cdpr_tools.benchmarks (--help), e.g.
#   scripts/bench.sh --duration 5 --lengths 1,5 --suite-duration 2 --json
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"
for arg in "$@"; do
  case "$arg" in
    -h|--help)  # the script's own lines, then (if built) the module's options; no setup
      sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
      if [ -x "$REPO/.venv/bin/python" ]; then
        echo
        set +u
        # shellcheck disable=SC1091
        . "$REPO/.venv/bin/cdpr-env"
        set -u
        exec python -m cdpr_tools.benchmarks --help
      fi
      echo "(run scripts/setup.sh first for the full list of options)"
      exit 0 ;;
  esac
done
"$REPO/scripts/setup.sh"
set +u
# shellcheck disable=SC1091
. "$REPO/.venv/bin/cdpr-env"
set -u
# own DDS domain, loopback only (as the tests do)
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((101 + $$ % 100))}"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_LOCALHOST_ONLY || true
echo "[bench] $(date -u +%Y-%m-%dT%H:%M:%SZ) commit $(git rev-parse --short HEAD 2>/dev/null || echo '?'), nproc $(nproc), ROS_DOMAIN_ID $ROS_DOMAIN_ID"
echo "[bench] command: python -m cdpr_tools.benchmarks $*"
exec python -m cdpr_tools.benchmarks "$@"
