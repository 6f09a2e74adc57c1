#!/usr/bin/env bash
# test_rt_audit_selftest: the real-time audit tool counts what it must and nothing else.
#   $1 librt_audit.so   $2 rt_audit_selftest
set -euo pipefail
lib=$1 bin=$2
out=$(LD_PRELOAD=$lib "$bin" 2>&1)
echo "$out"
# One allocation (new int: 4 bytes), its free and one lock on the audited thread; the other
# thread's vector and lock are not counted.
grep -q 'rt_audit service=rt_audit_selftest .* allocations=1 bytes=4 frees=1 locks=1 ' <<<"$out" ||
  { echo "FAIL: expected allocations=1 bytes=4 frees=1 locks=1"; exit 1; }
grep -q 'sites=alloc:' <<<"$out" || { echo "FAIL: the allocation site is not named"; exit 1; }
# Without the tool the hooks do nothing.
out=$("$bin" 2>&1)
[[ -z "$out" ]] || { echo "FAIL: output without the tool: $out"; exit 1; }
echo "rt_audit selftest: ok"
