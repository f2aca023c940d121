#!/usr/bin/env bash
# Build (scripts/setup.sh) and run the whole test suite against the built install:
# pytest on test/lib first with every ROS import refused (CDPR_TEST_NO_ROS=1: that half needs no
# ROS build), then on test/ros (and src/cdpr_monitor/test if present), then `ruff check` on src,
# tools and test, then mypy. Exits non-zero if setup, any test, the lint or the type check fails,
# or if pytest collected no test. Extra arguments go to pytest (e.g. scripts/test.sh -k msgs -x).
set -euo pipefail

case "${1:-}" in
  -h|--help)
    sed -n '2,6p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
    echo "pytest's own options: scripts/test.sh --pytest-help (after setup)"
    exit 0 ;;
  --pytest-help) shift; set -- --help "$@" ;;
esac

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"

t0=$(date +%s.%N)
"$REPO/scripts/setup.sh"
t1=$(date +%s.%N)

# The built install's environment (venv prefix + install/setup.bash), as a user would get
# with `source .venv/bin/cdpr-env` or `source install/setup.bash` (see README).
set +u
# shellcheck disable=SC1091
. "$REPO/.venv/bin/cdpr-env"
set -u

paths=(test/ros)
[ -d src/cdpr_monitor/test ] && paths+=(src/cdpr_monitor/test)

status=0
collected=0
run_pytest() {  # run_pytest LABEL ARGS...: pytest; exit 5 (nothing collected, e.g. a -k) counts as no test
  local label=$1; shift
  echo "[test] $label: pytest $*"
  set +e
  python -m pytest "$@"
  local rc=$?
  set -e
  if [ "$rc" -eq 0 ]; then
    collected=1
  elif [ "$rc" -ne 5 ]; then
    echo "[test] $label: pytest failed (exit $rc)" >&2
    status=1
    collected=1
  fi
}
# the ROS-free half first, every ROS import refused (test/helpers/no_ros.py)
CDPR_TEST_NO_ROS=1 run_pytest "ROS-free half" test/lib "$@"
run_pytest "ROS half" "${paths[@]}" "$@"
if [ "$collected" -eq 0 ]; then
  echo "[test] pytest collected no tests: failing" >&2
  status=1
fi
t2=$(date +%s.%N)

echo "[test] ruff check src tools test"
if ! ruff check --output-format concise src tools test; then
  echo "[test] ruff check failed" >&2
  status=1
fi
t3=$(date +%s.%N)

echo "[test] mypy (pyproject.toml [tool.mypy]: src/cdpr_monitor/cdpr_monitor, tools/cdpr_tools)"
if ! mypy --no-error-summary; then
  echo "[test] mypy failed" >&2
  status=1
fi
t4=$(date +%s.%N)

awk -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" -v e="$t4" \
  'BEGIN { printf "[test] timings: setup %.1f s, pytest %.1f s, ruff %.1f s, mypy %.1f s, total %.1f s\n", b-a, c-b, d-c, e-d, e-a }'
if [ "$status" -ne 0 ]; then
  echo "[test] FAILED" >&2
else
  echo "[test] OK"
fi
exit "$status"
