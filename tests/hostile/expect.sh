#!/usr/bin/env bash
# One case of the hostile corpus (cases.txt): runs probeplace with the arguments, then checks
# the exit code and that the output names what it should. Usage:
#   expect.sh PROBEPLACE CORPUS_DIR EXPECTED_EXIT "TEXT" ARGS...
set -u
bin=$1 corpus=$2 want=$3 text=$4
shift 4
tmp=$(mktemp -d)
# A file of someone else's, so that "-o %" names a folder that is not an output of ours.
echo "not ours" >"$tmp/notes.txt"
trap 'rm -rf "$tmp"' EXIT
args=()
for a in "$@"; do
  a=${a//@/$corpus}
  args+=("${a//%/$tmp}")
done
out=$("$bin" "${args[@]}" 2>&1)
rc=$?
if [ "$rc" != "$want" ]; then
  printf 'expected exit %s, got %s from: probeplace %s\n%s\n' "$want" "$rc" "${args[*]}" "$out" >&2
  exit 1
fi
if [[ "$out" != *"$text"* ]]; then
  printf 'exit %s as expected, but the output does not contain "%s":\n%s\n' "$rc" "$text" "$out" >&2
  exit 1
fi
# Nothing may be left beside the output folder: no staging folder of a failed run.
if compgen -G "$tmp/.*probeplace-tmp*" >/dev/null; then
  echo "a staging folder was left in $tmp" >&2
  exit 1
fi
exit 0
