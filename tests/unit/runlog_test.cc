#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl.h>
#include <google/protobuf/util/delimited_message_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "common/runlog/run_log.h"

namespace quad::runlog {
namespace {

using google::protobuf::util::MessageDifferencer;

// A fresh path in the test's temporary directory, removed when the fixture ends.
class RunLogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const char* tmp = std::getenv("TMPDIR");
    path_ = std::string(tmp != nullptr ? tmp : "/tmp") + "/runlog_test_" +
            std::to_string(::getpid()) + "_" + info->name() + ".pb";
  }
  void TearDown() override { std::remove(path_.c_str()); }

  std::string path_;
};

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void writeFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Bytes a record takes in the file: varint32 length prefix + body.
std::size_t framedSize(const pb::Record& record) {
  const auto size = static_cast<std::uint32_t>(record.ByteSizeLong());
  return google::protobuf::io::CodedOutputStream::VarintSize32(size) + size;
}

std::vector<pb::Record> readAll(RunLogReader& reader) {
  std::vector<pb::Record> records;
  pb::Record record;
  while (reader.next(&record)) {
    records.push_back(record);
  }
  return records;
}

pb::Record eventRecord(std::uint32_t vehicle_id, std::uint64_t count) {
  pb::Record record;
  record.set_monitor_time_ns(1'700'000'000'000'000'000 + static_cast<std::int64_t>(count));
  auto* event = record.mutable_event();
  event->set_vehicle_id(vehicle_id);
  event->set_kind("seq_gap");
  event->set_count(count);
  event->set_detail("states " + std::to_string(count) + " missed");
  return record;
}

// One record of every body type, every field set to a value other than its default.
std::vector<pb::Record> oneOfEach() {
  std::vector<pb::Record> records;
  std::int64_t t = 1'700'000'000'000'000'000;

  pb::Record r;
  r.set_monitor_time_ns(t++);
  auto* info = r.mutable_run_info();
  info->set_format_version(kFormatVersion);
  info->set_start_time_ns(t - 5);
  info->set_hostname("ground-station");
  info->set_domain_id(42);
  info->add_vehicle_filter(1);
  info->add_vehicle_filter(7);
  info->set_config_text("window_s: 2.5\nvehicle_ids: [1, 7]\n");
  info->set_window_s(2.5);
  records.push_back(r);

  r.Clear();
  r.set_monitor_time_ns(t++);
  auto* state = r.mutable_state();
  state->set_vehicle_id(1);
  state->set_seq(1234);
  state->set_sim_time_s(1.234);
  state->set_stamp_ns(987'654'321);
  for (int i = 0; i < 12; ++i) {
    state->add_x(0.1 * i - 0.3);
  }
  for (int i = 0; i < 4; ++i) {
    state->add_u_applied(4.9 + i);
  }
  state->set_answered_seq(1233);
  state->set_flags(1 | 2);
  state->set_source_time_ns(t - 100);
  state->set_reception_time_ns(t - 50);
  records.push_back(r);

  r.Clear();
  r.set_monitor_time_ns(t++);
  auto* control = r.mutable_control();
  control->set_vehicle_id(1);
  control->set_state_seq(1234);
  control->set_state_stamp_ns(987'654'321);
  control->set_state_source_time_ns(t - 400);
  control->set_state_reception_time_ns(t - 300);
  for (int i = 0; i < 4; ++i) {
    control->add_u(-0.01 * i + 4.905);
  }
  control->set_solve_time_ns(35'000);
  control->set_controller(pb::MODIFIED);
  control->set_law_generation(3);
  control->set_cycle(1235);
  control->set_source_time_ns(t - 200);
  control->set_reception_time_ns(t - 10);
  records.push_back(r);

  r.Clear();
  r.set_monitor_time_ns(t++);
  auto* status = r.mutable_status();
  status->set_vehicle_id(1);
  status->set_active_controller("modified");
  status->set_law_generation(3);
  status->set_active_since_seq(1000);
  status->set_active_since_valid(true);
  for (int i = 0; i < 6; ++i) {
    status->add_q_diag(1.0 + i);
  }
  for (int i = 0; i < 3; ++i) {
    status->add_r_diag(0.1 * (i + 1));
  }
  status->set_last_request_id(17);
  status->set_last_request_result(2);
  status->set_last_request_message("applied modified, generation 3");
  status->set_states_received(1235);
  status->set_controls_published(1230);
  status->set_states_rejected(2);
  status->set_solve_failures(3);
  status->set_seq_gaps(4);
  status->set_swaps_applied(5);
  status->set_swaps_rejected(6);
  status->set_stamp_ns(t - 1000);
  status->set_source_time_ns(t - 900);
  status->set_reception_time_ns(t - 800);
  records.push_back(r);

  r.Clear();
  r.set_monitor_time_ns(t++);
  auto* report = r.mutable_plant_report();
  report->set_vehicle_id(7);
  report->set_report_index(12);
  for (int i = 0; i < 3; ++i) {
    auto* sample = report->add_samples();
    sample->set_seq(100 + static_cast<std::uint64_t>(i));
    sample->set_loop_latency_ns(150'000 + i);
    sample->set_control_one_way_ns(-20 + i);  // negative: unsynchronized clocks
    sample->set_solve_time_ns(30'000 + i);
    sample->set_controller(i % 2 == 0 ? pb::CLASSIC : pb::MODIFIED);
    sample->set_late(i == 2);
  }
  report->set_cycles(103);
  report->set_controls_on_time(100);
  report->set_controls_late(1);
  report->set_controls_missing(2);
  report->set_controls_duplicate(3);
  report->set_controls_rejected(4);
  report->set_samples_dropped(5);
  report->set_failsafe_entries(6);
  report->set_failsafe_cycles(7);
  report->set_failsafe_active(true);
  report->set_overruns(8);
  report->set_deadline_misses(9);
  report->set_sim_time_s(0.103);
  report->set_source_time_ns(t - 70);
  report->set_reception_time_ns(t - 60);
  records.push_back(r);

  r.Clear();
  r.set_monitor_time_ns(t++);
  auto* swap = r.mutable_swap();
  swap->set_vehicle_id(1);
  swap->set_from_controller("classic");
  swap->set_to_controller("modified");
  swap->set_since_seq(1000);
  swap->set_law_generation(3);
  swap->set_request_id(17);
  records.push_back(r);

  r.Clear();
  r.set_monitor_time_ns(t++);
  auto* transient = r.mutable_transient();
  transient->set_vehicle_id(1);
  transient->set_controller("modified");
  transient->set_since_seq(1000);
  transient->set_duration_s(1.75);
  transient->set_cost(12.5);
  transient->set_peak_attitude_deviation_rad(0.21);
  transient->set_samples(1750);
  records.push_back(r);

  records.push_back(eventRecord(7, 3));
  return records;
}

TEST_F(RunLogTest, RoundTripsEveryRecordType) {
  // GIVEN one record of each body type, every field set
  const std::vector<pb::Record> records = oneOfEach();
  ASSERT_EQ(records.size(), 8u);
  {
    RunLogWriter writer(path_, 1.0);
    for (const auto& record : records) {
      writer.write(record);
    }
    EXPECT_EQ(writer.recordsWritten() + writer.recordsBuffered(), records.size());
  }  // WHEN the writer is destroyed (flush + close)

  // THEN they read back equal, in order, with nothing truncated or corrupt
  RunLogReader reader(path_);
  const std::vector<pb::Record> read = readAll(reader);
  ASSERT_EQ(read.size(), records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(read[i].body_case(), records[i].body_case()) << i;
    EXPECT_TRUE(MessageDifferencer::Equals(read[i], records[i])) << read[i].DebugString();
  }
  EXPECT_EQ(reader.recordsRead(), records.size());
  EXPECT_FALSE(reader.truncatedTail());
  EXPECT_EQ(reader.bytesSkipped(), 0u);
  EXPECT_EQ(reader.corruptRecords(), 0u);
}

TEST_F(RunLogTest, FormatIsProtobufDelimited) {
  // Written by RunLogWriter, read by protobuf's delimited reader...
  const std::vector<pb::Record> records = oneOfEach();
  {
    RunLogWriter writer(path_, 0.0);
    for (const auto& record : records) {
      writer.write(record);
    }
  }
  {
    std::ifstream in(path_, std::ios::binary);
    google::protobuf::io::IstreamInputStream stream(&in);
    for (const auto& record : records) {
      pb::Record read;
      bool clean_eof = false;
      ASSERT_TRUE(
          google::protobuf::util::ParseDelimitedFromZeroCopyStream(&read, &stream, &clean_eof));
      EXPECT_TRUE(MessageDifferencer::Equals(read, record));
    }
    pb::Record extra;
    bool clean_eof = false;
    EXPECT_FALSE(
        google::protobuf::util::ParseDelimitedFromZeroCopyStream(&extra, &stream, &clean_eof));
    EXPECT_TRUE(clean_eof);
  }
  // ... and written by protobuf's delimited writer, read by RunLogReader.
  {
    std::ostringstream out;
    for (const auto& record : records) {
      ASSERT_TRUE(google::protobuf::util::SerializeDelimitedToOstream(record, &out));
    }
    writeFile(path_, out.str());
  }
  RunLogReader reader(path_);
  EXPECT_EQ(readAll(reader).size(), records.size());
  EXPECT_FALSE(reader.truncatedTail());
}

TEST_F(RunLogTest, TruncationAtEveryOffsetOfLastRecordKeepsPreviousRecords) {
  // GIVEN a file of records whose last one is large enough for a 2-byte length prefix
  std::vector<pb::Record> records = oneOfEach();
  pb::Record last = eventRecord(9, 99);
  last.mutable_event()->set_detail(std::string(200, 'd'));
  records.push_back(last);
  {
    RunLogWriter writer(path_, 0.0);
    for (const auto& record : records) {
      writer.write(record);
    }
  }
  const std::string full = readFile(path_);
  const std::size_t last_size = framedSize(last);
  ASSERT_GT(last_size, 200u);
  ASSERT_EQ(google::protobuf::io::CodedOutputStream::VarintSize32(
                static_cast<std::uint32_t>(last.ByteSizeLong())),
            2u);
  const std::size_t last_start = full.size() - last_size;

  // WHEN the file is cut at every offset from the start of the last record to its end
  for (std::size_t cut = last_start; cut <= full.size(); ++cut) {
    writeFile(path_, full.substr(0, cut));
    RunLogReader reader(path_);
    const std::vector<pb::Record> read = readAll(reader);

    // THEN all the previous records are read, and a cut inside the last record is reported
    const bool complete = cut == full.size();
    ASSERT_EQ(read.size(), complete ? records.size() : records.size() - 1) << "cut " << cut;
    for (std::size_t i = 0; i < read.size(); ++i) {
      ASSERT_TRUE(MessageDifferencer::Equals(read[i], records[i])) << "cut " << cut;
    }
    const bool inside = cut != last_start && !complete;
    EXPECT_EQ(reader.truncatedTail(), inside) << "cut " << cut;
    EXPECT_EQ(reader.bytesSkipped(), inside ? cut - last_start : 0u) << "cut " << cut;
    EXPECT_EQ(reader.corruptRecords(), 0u) << "cut " << cut;
    // Reading on at the end stays at the end.
    pb::Record more;
    EXPECT_FALSE(reader.next(&more));
    EXPECT_EQ(reader.truncatedTail(), inside);
  }
}

TEST_F(RunLogTest, CorruptBodyIsSkippedAndCounted) {
  // GIVEN three records whose second has a body protobuf cannot parse: its first byte becomes
  // the tag of field 1 with wire type 7, which does not exist
  const std::vector<pb::Record> records = {eventRecord(1, 1), eventRecord(2, 2), eventRecord(3, 3)};
  {
    RunLogWriter writer(path_, 0.0);
    for (const auto& record : records) {
      writer.write(record);
    }
  }
  std::string bytes = readFile(path_);
  const std::size_t second_body = framedSize(records[0]) + 1;  // 1-byte length prefix
  bytes[second_body] = static_cast<char>(0x0F);
  writeFile(path_, bytes);
  {
    pb::Record check;
    ASSERT_FALSE(check.ParseFromArray(bytes.data() + second_body,
                                      static_cast<int>(framedSize(records[1]) - 1)));
  }

  // WHEN it is read
  RunLogReader reader(path_);
  const std::vector<pb::Record> read = readAll(reader);

  // THEN the first and third records come back and the second is counted as corrupt
  ASSERT_EQ(read.size(), 2u);
  EXPECT_TRUE(MessageDifferencer::Equals(read[0], records[0]));
  EXPECT_TRUE(MessageDifferencer::Equals(read[1], records[2]));
  EXPECT_EQ(reader.corruptRecords(), 1u);
  EXPECT_EQ(reader.recordsRead(), 2u);
  EXPECT_FALSE(reader.truncatedTail());
}

TEST_F(RunLogTest, MalformedLengthPrefixEndsReadWithoutCrash) {
  // GIVEN a valid record followed by a varint that does not fit 32 bits and garbage
  const pb::Record first = eventRecord(1, 1);
  {
    RunLogWriter writer(path_, 0.0);
    writer.write(first);
  }
  const std::string tail = "\xFF\xFF\xFF\xFF\xFF\xFF\x01garbage";
  writeFile(path_, readFile(path_) + tail);

  // WHEN it is read THEN the valid record comes back and the rest is reported skipped
  RunLogReader reader(path_);
  const std::vector<pb::Record> read = readAll(reader);
  ASSERT_EQ(read.size(), 1u);
  EXPECT_TRUE(reader.truncatedTail());
  EXPECT_EQ(reader.bytesSkipped(), tail.size());
}

TEST_F(RunLogTest, HugeLengthPrefixIsATruncatedTail) {
  // A length prefix of INT32_MAX on a tiny file: reported as truncated, without allocating 2 GB.
  writeFile(path_, std::string("\xFF\xFF\xFF\xFF\x07", 5) + "abc");
  RunLogReader reader(path_);
  pb::Record record;
  EXPECT_FALSE(reader.next(&record));
  EXPECT_TRUE(reader.truncatedTail());
  EXPECT_EQ(reader.bytesSkipped(), 8u);
}

TEST_F(RunLogTest, RecordsSurviveSigkillOfTheWriter) {
  constexpr int kRecords = 500;
  // GIVEN a child process that writes records with flush_period 0 and is then SIGKILLed
  const pid_t child = ::fork();
  ASSERT_GE(child, 0) << std::strerror(errno);
  if (child == 0) {
    // Child: no gtest assertions, and no destructor runs (SIGKILL).
    try {
      RunLogWriter writer(path_, 0.0);
      for (int i = 0; i < kRecords; ++i) {
        writer.write(eventRecord(1, static_cast<std::uint64_t>(i)));
      }
      writer.flush();
      ::kill(::getpid(), SIGKILL);
    } catch (...) {
    }
    ::_exit(3);  // reached only if something failed
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);
  ASSERT_EQ(WTERMSIG(status), SIGKILL);

  // THEN every record is in the file
  RunLogReader reader(path_);
  const std::vector<pb::Record> read = readAll(reader);
  ASSERT_EQ(read.size(), static_cast<std::size_t>(kRecords));
  for (int i = 0; i < kRecords; ++i) {
    EXPECT_EQ(read[static_cast<std::size_t>(i)].event().count(), static_cast<std::uint64_t>(i));
  }
  EXPECT_FALSE(reader.truncatedTail());
  EXPECT_EQ(reader.corruptRecords(), 0u);
}

TEST_F(RunLogTest, SigkillLosesOnlyUnflushedRecords) {
  // GIVEN a child that flushes 10 records, buffers 5 more under a long period, then is killed
  const pid_t child = ::fork();
  ASSERT_GE(child, 0) << std::strerror(errno);
  if (child == 0) {
    try {
      RunLogWriter writer(path_, 3600.0);
      for (int i = 0; i < 10; ++i) {
        writer.write(eventRecord(1, static_cast<std::uint64_t>(i)));
      }
      writer.flush();
      for (int i = 10; i < 15; ++i) {
        writer.write(eventRecord(1, static_cast<std::uint64_t>(i)));
      }
      ::kill(::getpid(), SIGKILL);
    } catch (...) {
    }
    ::_exit(3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));

  // THEN exactly the flushed records are in the file
  RunLogReader reader(path_);
  EXPECT_EQ(readAll(reader).size(), 10u);
  EXPECT_FALSE(reader.truncatedTail());
}

TEST_F(RunLogTest, LongPeriodKeepsDataBufferedUntilFlush) {
  RunLogWriter writer(path_, 3600.0);
  writer.write(eventRecord(1, 1));
  writer.write(eventRecord(1, 2));
  writer.flushIfDue();  // not due: the period has not run out
  {
    RunLogReader reader(path_);
    pb::Record record;
    EXPECT_FALSE(reader.next(&record));
    EXPECT_FALSE(reader.truncatedTail());
  }
  writer.flush();
  RunLogReader reader(path_);
  EXPECT_EQ(readAll(reader).size(), 2u);
  EXPECT_EQ(writer.recordsWritten(), 2u);
}

TEST_F(RunLogTest, ZeroPeriodMakesEachWriteVisible) {
  RunLogWriter writer(path_, 0.0);
  RunLogReader reader(path_);  // follows the file as it grows
  pb::Record record;
  EXPECT_FALSE(reader.next(&record));
  for (std::uint64_t i = 0; i < 5; ++i) {
    writer.write(eventRecord(1, i));
    ASSERT_TRUE(reader.next(&record)) << i;
    EXPECT_EQ(record.event().count(), i);
    EXPECT_FALSE(reader.next(&record));
  }
}

TEST_F(RunLogTest, FlushIfDueFlushesOnceThePeriodHasPassed) {
  using Clock = std::chrono::steady_clock;
  constexpr auto kPeriod = std::chrono::milliseconds(200);
  const Clock::time_point opened = Clock::now();
  RunLogWriter writer(path_, std::chrono::duration<double>(kPeriod).count());
  writer.write(eventRecord(1, 1));
  // The write was only due (and flushed) if it came after the period; on a very loaded machine
  // it may, and then there is nothing to check here.
  const bool written_within_period = Clock::now() - opened < kPeriod;
  std::this_thread::sleep_until(opened + kPeriod + std::chrono::milliseconds(50));
  if (written_within_period) {
    RunLogReader reader(path_);
    pb::Record record;
    EXPECT_FALSE(reader.next(&record));  // idle writer: no later write() has flushed it
  }
  writer.flushIfDue();
  RunLogReader reader(path_);
  EXPECT_EQ(readAll(reader).size(), 1u);
}

TEST_F(RunLogTest, ReaderResumesAfterAPartialRecordIsCompleted) {
  // A reader following a live file can meet a record the writer has only partly handed over.
  std::string bytes;
  {
    RunLogWriter writer(path_, 0.0);
    writer.write(eventRecord(1, 1));
    writer.write(eventRecord(1, 2));
  }
  bytes = readFile(path_);
  const std::size_t first = framedSize(eventRecord(1, 1));
  writeFile(path_, bytes.substr(0, first + 3));

  RunLogReader reader(path_);
  pb::Record record;
  ASSERT_TRUE(reader.next(&record));
  EXPECT_FALSE(reader.next(&record));
  EXPECT_TRUE(reader.truncatedTail());
  EXPECT_EQ(reader.bytesSkipped(), 3u);

  std::ofstream(path_, std::ios::binary | std::ios::app) << bytes.substr(first + 3);
  ASSERT_TRUE(reader.next(&record));
  EXPECT_EQ(record.event().count(), 2u);
  EXPECT_FALSE(reader.truncatedTail());
  EXPECT_FALSE(reader.next(&record));
}

TEST_F(RunLogTest, OpenFailureNamesThePath) {
  const std::string bad = "/nonexistent_dir_for_runlog_test/run.pb";
  try {
    RunLogWriter writer(bad, 0.0);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::strerror(ENOENT)), std::string::npos) << e.what();
  }
  try {
    RunLogReader reader(bad);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::strerror(ENOENT)), std::string::npos) << e.what();
  }
}

TEST_F(RunLogTest, RejectsNegativeOrNanFlushPeriod) {
  EXPECT_THROW(RunLogWriter(path_, -1.0), std::invalid_argument);
  EXPECT_THROW(RunLogWriter(path_, std::nan("")), std::invalid_argument);
}

TEST_F(RunLogTest, ConcurrentWritesFromFourThreadsAreAllReadable) {
  constexpr std::uint32_t kThreads = 4;
  constexpr std::uint64_t kPerThread = 2000;
  {
    // A short period, so that flushes happen while other threads append.
    RunLogWriter writer(path_, 0.0005);
    std::vector<std::thread> threads;
    for (std::uint32_t t = 0; t < kThreads; ++t) {
      threads.emplace_back([&writer, t] {
        for (std::uint64_t i = 0; i < kPerThread; ++i) {
          writer.write(eventRecord(t, i));
        }
      });
    }
    for (auto& thread : threads) {
      thread.join();
    }
    writer.flush();
    EXPECT_EQ(writer.recordsWritten(), kThreads * kPerThread);
  }
  RunLogReader reader(path_);
  const std::vector<pb::Record> read = readAll(reader);
  ASSERT_EQ(read.size(), kThreads * kPerThread);
  EXPECT_EQ(reader.corruptRecords(), 0u);
  EXPECT_FALSE(reader.truncatedTail());
  // Every thread's records are there, whole and in the order that thread wrote them.
  std::map<std::uint32_t, std::uint64_t> next_count;
  for (const auto& record : read) {
    ASSERT_EQ(record.body_case(), pb::Record::kEvent);
    const std::uint32_t t = record.event().vehicle_id();
    ASSERT_LT(t, kThreads);
    EXPECT_EQ(record.event().count(), next_count[t]);
    EXPECT_EQ(record.event().detail(), "states " + std::to_string(next_count[t]) + " missed");
    ++next_count[t];
  }
}

// A disk of `capacity` bytes behind RunLogWriter's pwrite: writes what fits (a short write at
// the edge), then fails with ENOSPC. Counts its calls.
struct FakeDisk {
  std::size_t capacity = 0;
  std::size_t used = 0;
  int calls = 0;
  WriteAtFunction fn() {
    return [this](int fd, const void* buf, std::size_t n, off_t offset) -> ssize_t {
      ++calls;
      const auto at = static_cast<std::size_t>(offset);
      if (at >= capacity) {
        errno = ENOSPC;
        return -1;
      }
      const std::size_t k = std::min(n, capacity - at);
      const ssize_t w = ::pwrite(fd, buf, k, offset);
      if (w > 0) used = std::max(used, at + static_cast<std::size_t>(w));
      return w;
    };
  }
};

// GIVEN a disk that fills up in the middle of a record, a writer flushing every record with a
// bounded buffer and a retry period that does not run out during the test
// WHEN records keep coming, THEN the disk is tried once, not once per record; the file holds
// only whole records (the torn one is cut off) and exactly recordsWritten() of them; the
// buffer stops at its bound and every further record is dropped and counted
// WHEN space returns and the writer flushes THEN writing resumes where the file ends and the
// file reads back exactly the records that were not dropped, in order.
TEST_F(RunLogTest, FullDiskKeepsWholeRecordsBoundsTheBufferAndResumes) {
  const std::size_t framed = framedSize(eventRecord(1, 200));  // counts 200..1000: same size
  FakeDisk disk;
  disk.capacity = 10 * framed + framed / 2;  // the 11th record is cut short
  RunLogWriterOptions options;
  options.flush_period_s = 0.0;
  options.retry_period_s = 3600.0;
  options.max_buffer_bytes = 20 * framed;
  options.write_at = disk.fn();
  RunLogWriter writer(path_, options);

  constexpr std::uint64_t kRecords = 100;
  int errors = 0;
  std::uint64_t refused = 0;
  for (std::uint64_t i = 200; i < 200 + kRecords; ++i) {
    try {
      if (!writer.write(eventRecord(1, i))) ++refused;
    } catch (const std::system_error& e) {
      ++errors;
      EXPECT_EQ(e.code().value(), ENOSPC);
      EXPECT_NE(std::string(e.what()).find(path_), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(errors, 1);
  EXPECT_EQ(disk.calls, 12);  // 10 whole records, the short write, the ENOSPC
  EXPECT_EQ(writer.recordsWritten(), 10u);
  EXPECT_EQ(writer.writeFailures(), 1u);
  EXPECT_EQ(writer.recordsBuffered(), 20u);  // the bound
  EXPECT_EQ(writer.recordsDropped(), kRecords - 30);
  EXPECT_EQ(refused, kRecords - 30);
  writer.flushIfDue();  // within the retry period: no attempt
  EXPECT_EQ(disk.calls, 12);
  {
    RunLogReader reader(path_);
    EXPECT_EQ(readAll(reader).size(), 10u);
    EXPECT_FALSE(reader.truncatedTail());  // the torn 11th record was cut off
    EXPECT_EQ(reader.corruptRecords(), 0u);
  }

  disk.capacity = std::size_t{1} << 30;  // space returns
  writer.flush();
  EXPECT_EQ(writer.recordsWritten(), 30u);
  EXPECT_EQ(writer.recordsBuffered(), 0u);
  EXPECT_TRUE(writer.write(eventRecord(1, 1000)));  // writes at once again (period 0)
  EXPECT_EQ(writer.recordsWritten(), 31u);
  EXPECT_EQ(writer.recordsWritten() + writer.recordsDropped(), kRecords + 1);

  RunLogReader reader(path_);
  const std::vector<pb::Record> read = readAll(reader);
  ASSERT_EQ(read.size(), 31u);
  EXPECT_FALSE(reader.truncatedTail());
  for (std::size_t k = 0; k < 30; ++k) EXPECT_EQ(read[k].event().count(), 200 + k);
  EXPECT_EQ(read[30].event().count(), 1000u);
}

// GIVEN a writer on a disk that stays full WHEN it is given its last flush THEN what is still
// buffered is counted as dropped: written + dropped = every record given.
TEST_F(RunLogTest, FinalFlushOnAFullDiskCountsTheBufferedRecordsAsDropped) {
  FakeDisk disk;
  disk.capacity = 0;
  RunLogWriterOptions options;
  options.flush_period_s = 3600.0;
  options.write_at = disk.fn();
  RunLogWriter writer(path_, options);
  for (std::uint64_t i = 0; i < 7; ++i) EXPECT_TRUE(writer.write(eventRecord(1, i)));
  EXPECT_THROW(writer.flushFinal(), std::system_error);
  EXPECT_EQ(writer.recordsWritten(), 0u);
  EXPECT_EQ(writer.recordsBuffered(), 0u);
  EXPECT_EQ(writer.recordsDropped(), 7u);
}

// GIVEN /dev/full (every write fails with ENOSPC) and a writer that flushes every record with
// the default 1 s retry period WHEN 2000 records are written THEN write(2) is tried at most
// once per started second, not per record, and none of the records counts as written.
TEST_F(RunLogTest, DevFullIsRetriedAtABoundedRateAndNothingCountsAsWritten) {
  const auto start = std::chrono::steady_clock::now();
  RunLogWriter writer("/dev/full", 0.0);
  int errors = 0;
  for (std::uint64_t i = 0; i < 2000; ++i) {
    try {
      writer.write(eventRecord(1, i));
    } catch (const std::system_error& e) {
      ++errors;
      EXPECT_EQ(e.code().value(), ENOSPC);
    }
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(errors, 1);
  EXPECT_LE(errors, 1 + static_cast<int>(elapsed_s) + 1);  // a bound, not a timing assertion
  EXPECT_EQ(writer.recordsWritten(), 0u);
  EXPECT_EQ(writer.recordsBuffered() + writer.recordsDropped(), 2000u);
}

TEST_F(RunLogTest, RejectsAZeroBufferBoundAndABadRetryPeriod) {
  RunLogWriterOptions zero;
  zero.max_buffer_bytes = 0;
  EXPECT_THROW(RunLogWriter(path_, zero), std::invalid_argument);
  RunLogWriterOptions retry;
  retry.retry_period_s = 0.0;
  EXPECT_THROW(RunLogWriter(path_, retry), std::invalid_argument);
}

// GIVEN a pipe as the log (quad_monitor --log /dev/stdout | ...), which cannot be written at an
// offset WHEN records are written and flushed THEN they arrive in the pipe whole and in order.
TEST(RunLogWriterPipe, AppendsToAPipe) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  {
    RunLogWriter writer("/proc/self/fd/" + std::to_string(fds[1]), 0.0);
    for (std::uint64_t i = 0; i < 3; ++i) writer.write(eventRecord(1, i));
    writer.flush();
    EXPECT_EQ(writer.recordsWritten(), 3u);
  }
  ::close(fds[1]);
  std::string bytes;
  char chunk[4096];
  for (ssize_t n; (n = ::read(fds[0], chunk, sizeof chunk)) > 0;) {
    bytes.append(chunk, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  google::protobuf::io::ArrayInputStream raw(bytes.data(), static_cast<int>(bytes.size()));
  for (std::uint64_t i = 0; i < 3; ++i) {
    pb::Record r;
    bool clean_eof = false;
    ASSERT_TRUE(google::protobuf::util::ParseDelimitedFromZeroCopyStream(&r, &raw, &clean_eof));
    EXPECT_EQ(r.event().count(), i);
  }
}

}  // namespace
}  // namespace quad::runlog
