// Writes the seed corpora of the fuzz targets that take binary input (their layouts are defined
// by the targets in this directory). Run by hand after a change of a format, output committed:
//   build-fuzz/tests/fuzz/fuzz_make_seeds tests/fuzz/corpus
// The text-format config targets are seeded with copies of deploy/config/*.pb.txt instead.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "common/runlog/run_log.h"
#include "common/runlog/runlog.pb.h"
#include "services/dds/topics.h"

namespace {

namespace fs = std::filesystem;

void writeFile(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

// fuzz_topic_types: <topic index> <serialized default sample of that topic's type>.
void topicSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  for (std::size_t i = 0; i < quad::services::kTopics.size(); ++i) {
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type(
        quad::services::kTopics[i]->make_type(*quad::services::kTopics[i], nullptr));
    void* sample = type->createData();
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type->m_typeSize);
    if (!type->serialize(sample, &payload)) throw std::runtime_error("serialize failed");
    std::vector<uint8_t> bytes{static_cast<uint8_t>(i)};
    bytes.insert(bytes.end(), payload.data, payload.data + payload.length);
    type->deleteData(sample);
    writeFile(dir / ("topic_" + std::to_string(i)), bytes);
  }
}

// fuzz_runlog_reader: a short well-formed run log and the same log with a torn last record.
void runlogSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path log = dir / "run.qlog";
  {
    quad::runlog::RunLogWriter writer(log.string(), 0.0);
    quad::runlog::pb::Record r;
    r.set_monitor_time_ns(1);
    r.mutable_run_info()->set_format_version(1);
    r.mutable_run_info()->set_hostname("seed");
    writer.write(r);
    r.Clear();
    auto* s = r.mutable_state();
    s->set_vehicle_id(1);
    s->set_seq(7);
    for (int i = 0; i < 12; ++i) s->add_x(0.1 * i);
    for (int i = 0; i < 4; ++i) s->add_u_applied(1.0);
    writer.write(r);
    r.Clear();
    r.mutable_control()->set_vehicle_id(1);
    r.mutable_control()->set_state_seq(7);
    writer.write(r);
  }
  std::ifstream in(log, std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  bytes.resize(bytes.size() - 3);
  writeFile(dir / "torn.qlog", bytes);
}

// fuzz_swap_request: <selector> <weights flag> <6 + 3 big-endian doubles>.
void swapSeeds(const fs::path& dir) {
  fs::create_directories(dir);
  auto request = [](uint8_t selector, bool weights, double q, double r) {
    std::vector<uint8_t> bytes{selector, static_cast<uint8_t>(weights ? 1 : 0)};
    for (int i = 0; i < 9; ++i) {
      const double v = i < 6 ? q : r;
      uint64_t bits = 0;
      std::memcpy(&bits, &v, sizeof v);
      for (int b = 7; b >= 0; --b) bytes.push_back(static_cast<uint8_t>(bits >> (8 * b)));
    }
    return bytes;
  };
  writeFile(dir / "classic", request(0, false, 0.0, 0.0));
  writeFile(dir / "modified_q100_r1", request(1, true, 100.0, 1.0));
  writeFile(dir / "classic_q1_r100", request(0, true, 1.0, 100.0));
  writeFile(dir / "modified_q1e6_r1e-3", request(1, true, 1e6, 1e-3));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds <corpus dir>\n";
    return 2;
  }
  const fs::path root = argv[1];
  topicSeeds(root / "fuzz_topic_types");
  runlogSeeds(root / "fuzz_runlog_reader");
  swapSeeds(root / "fuzz_swap_request");
  return 0;
}
