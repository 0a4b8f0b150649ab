#!/usr/bin/env bash
# The binaries that solve nothing link no solver: their dynamic section names no Ipopt (nor the MUMPS/HSL behind
# it). Usage: linked_solvers.sh BIN_DIR NAME...   Fails naming each binary and the solver library it needs.
set -euo pipefail
bin_dir=$1
shift
status=0
for name in "$@"; do
  exe="$bin_dir/$name"
  if [ ! -x "$exe" ]; then
    echo "FAIL: $exe is not built"
    status=1
    continue
  fi
  needed=$(readelf -d "$exe" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
  solvers=$(echo "$needed" | grep -E '^lib(ipopt|coinmumps|dmumps|hsl)' || true)
  if [ -n "$solvers" ]; then
    echo "FAIL: $name links $(echo "$solvers" | tr '\n' ' ')"
    status=1
  else
    echo "ok: $name ($(echo "$needed" | wc -l) libraries, no solver)"
  fi
done
exit $status
