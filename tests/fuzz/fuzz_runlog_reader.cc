// libFuzzer target: the run-log reader (common/runlog/run_log.h) on arbitrary file contents. Its
// contract: it never throws on the content of a file, reads every complete record that parses,
// and accounts for the rest (a torn tail or corrupt records). A violated accounting invariant
// aborts, so it is reported as a finding like a crash.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/runlog/run_log.h"
#include "common/runlog/runlog.pb.h"

namespace {

const std::string& scratchPath() {
  static const std::string path =
      "/tmp/quad_fuzz_runlog_" + std::to_string(static_cast<long>(getpid())) + ".qlog";
  return path;
}

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "run-log reader invariant violated: %s\n", what);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::FILE* f = std::fopen(scratchPath().c_str(), "wb");
  if (f == nullptr) std::abort();
  check(std::fwrite(data, 1, size, f) == size, "scratch file written");
  std::fclose(f);

  quad::runlog::RunLogReader reader(scratchPath());
  quad::runlog::pb::Record record;
  uint64_t records = 0;
  while (reader.next(&record)) {
    ++records;
    check(records <= size, "at most one record per input byte");
  }
  check(reader.recordsRead() == records, "recordsRead() counts the records returned");
  check(reader.bytesSkipped() <= size, "skipped bytes within the file");
  check(reader.truncatedTail() == (reader.bytesSkipped() > 0),
        "a torn tail exactly when bytes were skipped");
  // A second pass after the end returns nothing new: the file did not grow.
  check(!reader.next(&record), "nothing after the end of an unchanged file");
  return 0;
}
