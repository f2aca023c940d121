#!/usr/bin/env bash
# Speed benchmarks (issue 6 item 1): one table with
#   (a) the offline certifier on the paper's 20 s circle (cdpr-monitor bench --json, own process),
#   (b) the node suite over loopback DDS, winch_sim at 1 kHz real time + certifier + recorder:
#       end-to-end latency WinchState -> CableState, certifier lag, dropped segments, bag losses,
#   (c) a recorder load test (publishing as fast as possible for a few seconds),
#   (d) cost vs number of cables (6, 7, 8, 12) and vs trajectory length (1, 5, 20 s),
#   (g) the paper's circle with gain 60 1/s (params/case_paper_high_gain.yaml: 5-cable stretches, II-E),
#   (h) Tracker.acquire time by cable count (the (d) cases, at their start).
# Benchmarks print figures; nothing here is a pass/fail test. About 3-5 minutes on 2 cores.
# Extra arguments go to python -m cdpr_monitor.benchmarks (--help), e.g.
#   scripts/bench.sh --duration 5 --lengths 1,5 --suite-duration 2 --json
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"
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
echo "[bench] command: python -m cdpr_monitor.benchmarks $*"
exec python -m cdpr_monitor.benchmarks "$@"
