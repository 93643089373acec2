#!/usr/bin/env bash
# Runs one command under Oclgrind with its checks on (memory errors are always checked; plus API
# misuse, data races and uninitialised values) and judges Oclgrind's log:
#   run.sh clean OCLGRIND COMMAND...        passes when COMMAND passes and the log is empty
#   run.sh clean-but-uninitialized OCLGRIND COMMAND...
#                                           the same without the uninitialised-value check, for
#                                           kernels that carry a vector value round a loop:
#                                           Oclgrind 21.10's check dies of SIGSEGV on those
#                                           (minimal.cc vector-loop)
#   run.sh report-only-in KERNEL OTHER OCLGRIND COMMAND...
#                                           passes when COMMAND passes, the log reports KERNEL
#                                           and says nothing of OTHER (a simulator's defect shown
#                                           by a minimal kernel: tests/oclgrind/minimal.cc)
# The device is Oclgrind's (the only platform under it); no kernel binary is kept.
set -uo pipefail
mode=$1
shift
if [ "$mode" = report-only-in ]; then
  want=$1 other=$2
  shift 2
fi
oclgrind=$1
shift
checks=(--check-api --data-races --uninitialized)
if [ "$mode" = clean-but-uninitialized ]; then
  checks=(--check-api --data-races)
  mode=clean
fi
log=$(mktemp "${TMPDIR:-/tmp}/oclgrind.XXXXXX")
trap 'rm -f "$log"' EXIT
PROBEPLACE_DEVICE=oclgrind PROBEPLACE_KERNEL_CACHE=off \
  "$oclgrind" "${checks[@]}" --max-errors 20 --log "$log" "$@"
rc=$?
if [ "$rc" -ne 0 ]; then
  echo "oclgrind run: the command failed with exit code $rc" >&2
  cat "$log" >&2
  exit 1
fi
case "$mode" in
clean)
  if [ -s "$log" ]; then
    echo "oclgrind run: Oclgrind reported:" >&2
    cat "$log" >&2
    exit 1
  fi
  ;;
report-only-in)
  if ! grep -q "Kernel: $want\$" "$log" || grep -q "Kernel: $other\$" "$log"; then
    echo "oclgrind run: expected a report in $want and none in $other; the log:" >&2
    cat "$log" >&2
    exit 1
  fi
  echo "oclgrind run: reported in $want only, as expected"
  ;;
*)
  echo "run.sh: unknown mode $mode" >&2
  exit 2
  ;;
esac
