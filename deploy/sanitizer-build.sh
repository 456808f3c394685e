# Sourced by deploy/sanitize and deploy/fuzz: configures a clang-14 build folder for one
# sanitizer mode, so both scripts configure the same folder the same way and a second
# configure rebuilds nothing.
#
#   configure_sanitized address|thread BUILD_DIR
#
# address: AddressSanitizer + UndefinedBehaviorSanitizer, plus libFuzzer's coverage
#   instrumentation and RELAY_FUZZ=ON, so the fuzz targets build in the same folder.
# thread: ThreadSanitizer.
# Both -O1 with line tables only: reports stay readable at a fraction of full debug information's
# compile and link time, and -fno-sanitize-recover=all makes the first report fatal. Both are
# unity builds, as deploy/test's GCC build is (sources compiled eight to a batch).
configure_sanitized() {
  local mode=$1 build=$2 flags link extra=()
  local common="-fno-omit-frame-pointer -fno-sanitize-recover=all"
  case "$mode" in
    address)
      flags="-fsanitize=address,undefined,fuzzer-no-link $common"
      link="-fsanitize=address,undefined"
      extra=(-DRELAY_FUZZ=ON) ;;
    thread)
      flags="-fsanitize=thread $common"
      link="-fsanitize=thread" ;;
    *) echo "configure_sanitized: unknown mode '$mode'" >&2; return 2 ;;
  esac
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
    -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_UNITY_BUILD=ON \
    -DCMAKE_EXE_LINKER_FLAGS="$link" -DCMAKE_SHARED_LINKER_FLAGS="$link" "${extra[@]}" >/dev/null
}
