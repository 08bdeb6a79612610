#!/usr/bin/env bash
# Every given binary resolves libfastrtps.so.2.9 to LIB_DIR (the patched Fast DDS of
# deploy/build_patched_fastdds.sh, through the RUNPATH CMake gives it), and LIB_DIR's PATCHES is
# what a build from deploy/fastdds_patches/ now records (build_patched_fastdds.sh --stamp).
# usage: fastdds_library_test.sh SOURCE_DIR LIB_DIR BINARY...
set -euo pipefail
src="$1" lib_dir="$2"
shift 2
fail=0
if [ "$(bash "$src/deploy/build_patched_fastdds.sh" --stamp)" != "$(cat "$lib_dir/PATCHES")" ]; then
  echo "FAIL: $lib_dir/PATCHES is not what deploy/fastdds_patches/ records now (--stamp)"
  fail=1
fi
for bin in "$@"; do
  # ldd resolves as the dynamic loader would, without running the binary. LD_LIBRARY_PATH is
  # cleared: it would override the RUNPATH under test.
  resolved="$(env -u LD_LIBRARY_PATH ldd "$bin" | awk '$1 == "libfastrtps.so.2.9" {print $3}')"
  if [ "$resolved" != "$lib_dir/libfastrtps.so.2.9" ]; then
    echo "FAIL: $(basename "$bin") loads libfastrtps.so.2.9 from '${resolved:-nowhere}', expected $lib_dir"
    fail=1
  else
    echo "ok: $(basename "$bin") -> $resolved"
  fi
done
exit "$fail"
