// quad_hostile: a Fast DDS participant that publishes raw, malformed payloads on one of the
// system's topics, as a hostile or broken participant would (docs/testing.md, Test tools).
//
// It joins the domain through services::DdsNode (same participant profile, same IDL contract in
// USER_DATA), registers a raw TopicDataType under the SAME registered type name as the topic's
// real type (the bare IDL name, topics.h; --type-name to play another type) and creates its
// writer from the topic's own writer profile, with a 1 ms DEADLINE on the loop topics, so it
// matches the real readers (the status topic is TRANSIENT_LOCAL: its last sample is replayed to
// readers that join later, as long as this process runs; see --linger). The payload bytes are
// written as given: the middleware never decodes them on this side.
//
// Kinds (CDR little endian unless said; the body starts with the vehicle id as the key field):
//   bad-encapsulation     encapsulation bytes 00 FF 00 00, then a zero body (fastcdr throws
//                         BadParamException on decoding)
//   truncated             a valid header and 6 body bytes (ends inside the second field)
//   random                random length and bytes (from --seed); every other one with a valid
//                         header
//   oversized             a valid header and a body 64 bytes longer than the type's maximum
//   huge-sequence-length  a sequence/string length of 0xFFFFFFF0 at the topic's first
//                         variable-length field (right after the key for the fixed-size types)
//   long-string           a 2000-character string at that field
//
// stdout: key=value lines at exit: samples_sent, readers_matched, unauthorized_participants. Exit 0
// when every sample was written, 1 if fewer than --readers readers matched within --wait or a write
// failed, 2 for bad usage.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "services/dds/dds_node.h"
#include "services/dds/topics.h"
#include "services/runtime/cli.h"
#include "services/runtime/shutdown.h"
#include "services/runtime/startup.h"
#include "services/runtime/summary.h"

namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;
using quad::services::UsageError;

const char* const kKinds[] = {"bad-encapsulation",    "truncated",  "random", "oversized",
                              "huge-sequence-length", "long-string"};

// A payload as bytes; the raw type copies it into the RTPS payload untouched.
using Bytes = std::vector<uint8_t>;

// The real type's registered name and maximum payload size [bytes], and the offset in the body
// (after the 4-byte encapsulation) of its first variable-length field.
struct TopicShape {
  std::string type_name;
  uint32_t max_size = 0;
  std::size_t variable_offset = 4;
};

TopicShape shapeOf(const quad::services::TopicSpec& spec) {
  dds::TypeSupport real(spec.make_type(spec, nullptr));
  TopicShape shape;
  shape.type_name = real.get_type_name();
  shape.max_size = real->m_typeSize;
  const std::string name = spec.name;
  // uint32 key (4) + pad (4) + uint64 (8) before the string / sequence.
  if (name == quad::services::kSwapRequestTopic.name) shape.variable_offset = 16;
  if (name == quad::services::kPlantReportTopic.name) shape.variable_offset = 16;
  // The status string right after the key.
  if (name == quad::services::kControllerStatusTopic.name) shape.variable_offset = 4;
  return shape;
}

// Registered under the real type's name; serialize() copies the Bytes given to write().
class RawType final : public dds::TopicDataType {
 public:
  RawType(const std::string& name, uint32_t max_size, uint32_t vehicle) : vehicle_(vehicle) {
    setName(name.c_str());
    m_typeSize = max_size;
    m_isGetKeyDefined = true;  // the topics are keyed: an unkeyed writer would not match
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const Bytes& b = *static_cast<const Bytes*>(data);
    if (b.size() > payload->max_size) return false;
    if (!b.empty()) std::memcpy(payload->data, b.data(), b.size());
    payload->length = static_cast<uint32_t>(b.size());
    payload->encapsulation = b.size() > 1 && b[1] == 0 ? CDR_BE : CDR_LE;
    return true;
  }
  // Never decodes (the every-N-th filter of a matched monitor calls it with a typed sample:
  // refusing passes the sample on unfiltered).
  bool deserialize(SerializedPayload_t*, void*) override { return false; }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    const auto size = static_cast<uint32_t>(static_cast<const Bytes*>(data)->size());
    return [size]() { return size; };
  }
  void* createData() override { return new Bytes(); }
  void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
  // The key the generated types compute for vehicle_id (big-endian uint32, zero padded): the
  // samples land in the instance of that vehicle.
  bool getKey(void*, InstanceHandle_t* handle, bool) override {
    for (int i = 0; i < 16; ++i) handle->value[i] = 0;
    handle->value[0] = static_cast<uint8_t>(vehicle_ >> 24);
    handle->value[1] = static_cast<uint8_t>(vehicle_ >> 16);
    handle->value[2] = static_cast<uint8_t>(vehicle_ >> 8);
    handle->value[3] = static_cast<uint8_t>(vehicle_);
    return true;
  }

 private:
  const uint32_t vehicle_;
};

void putU32(Bytes* b, uint32_t v) {  // little endian
  for (int i = 0; i < 4; ++i) b->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

Bytes header() {
  return {0x00, 0x01, 0x00, 0x00};  // CDR_LE, no options
}

// The body of a sample up to `offset`: the vehicle id, then zeros.
Bytes bodyPrefix(uint32_t vehicle, std::size_t offset) {
  Bytes b = header();
  putU32(&b, vehicle);
  while (b.size() < 4 + offset) b.push_back(0);
  return b;
}

Bytes makePayload(const std::string& kind, const TopicShape& shape, uint32_t vehicle,
                  std::mt19937_64* rng) {
  const std::size_t nominal = std::min<std::size_t>(shape.max_size, 256);
  if (kind == "bad-encapsulation") {
    Bytes b = {0x00, 0xFF, 0x00, 0x00};
    putU32(&b, vehicle);
    b.resize(std::max<std::size_t>(nominal, 8), 0);
    return b;
  }
  if (kind == "truncated") {
    Bytes b = bodyPrefix(vehicle, 4);
    b.push_back(0);
    b.push_back(0);
    return b;
  }
  if (kind == "random") {
    std::uniform_int_distribution<std::size_t> len(0, std::max<std::size_t>(nominal * 2, 16));
    std::uniform_int_distribution<int> byte(0, 255);
    Bytes b(len(*rng));
    for (auto& v : b) v = static_cast<uint8_t>(byte(*rng));
    if (b.size() >= 4 && ((*rng)() & 1) != 0) std::copy_n(header().begin(), 4, b.begin());
    return b;
  }
  if (kind == "oversized") {
    Bytes b = bodyPrefix(vehicle, 4);
    b.resize(shape.max_size + 64, 0);
    return b;
  }
  if (kind == "huge-sequence-length") {
    Bytes b = bodyPrefix(vehicle, shape.variable_offset);
    putU32(&b, 0xFFFFFFF0u);
    b.resize(b.size() + 16, 0x41);
    return b;
  }
  // long-string
  Bytes b = bodyPrefix(vehicle, shape.variable_offset);
  putU32(&b, 2001);
  b.insert(b.end(), 2000, 'A');
  b.push_back(0);
  return b;
}

const quad::services::TopicSpec* findTopic(const std::string& name) {
  for (const auto* spec : quad::services::kTopics) {
    if (name == spec->name) return spec;
  }
  return nullptr;
}

// A TopicSpec's make_type for the raw type: set per run (one topic per process).
TopicShape g_shape;
uint32_t g_vehicle = 1;
dds::TopicDataType* makeRawType(const quad::services::TopicSpec&,
                                std::shared_ptr<quad::services::MalformedSampleCounter>) {
  // Room for the oversized and long-string kinds.
  const uint32_t room = std::max<uint32_t>(g_shape.max_size, 4096) + 4096;
  return new RawType(g_shape.type_name, room, g_vehicle);
}

int run(int argc, char** argv) {
  std::string topic_name, kind, count_text = "10", rate_text = "100", seed_text = "1",
                                vehicle_text = "1", wait_text = "10", linger_text = "0", type_name,
                                readers_text = "1", settle_text = "0";
  std::string topics, kinds;
  for (const auto* spec : quad::services::kTopics) topics += std::string(" ") + spec->name;
  for (const char* k : kKinds) kinds += std::string(" ") + k;
  const quad::services::CommonFlags common{false, true, "info"};
  quad::services::Startup startup(
      "quad_hostile",
      "quad_hostile: publishes raw malformed samples on one topic of the system (a test tool)\n"
      "usage: quad_hostile [--domain N] [--profiles FILE] --topic NAME --kind KIND [--count N]\n"
      "                    [--rate HZ] [--seed S] [--vehicle ID] [--role R] [--wait S]\n"
      "                    [--readers N] [--settle S] [--linger S] [--type-name T]\n"
      "  --topic NAME   one of:" +
          topics +
          "\n"
          "  --kind KIND    one of:" +
          kinds +
          ", or every (the kinds in turn, sample i of kind i mod 6)\n"
          "  --count N      samples to send, [1, 1000000] (default 10)\n"
          "  --rate HZ      samples per second, (0, 100000] (default 100)\n"
          "  --seed S       seed of the random kind, an integer >= 0 (default 1)\n"
          "  --vehicle ID   key (vehicle_id) of the samples and the vehicle partition, [0, 2^31)\n"
          "                 (default 1)\n"
          "  --role R       DDS-Security identity: plant, controller, monitor or operator\n"
          "                 (default: the role allowed to publish --topic)\n"
          "  --wait S       wait up to S s for --readers matched readers first, [0, 3600]\n"
          "                 (default 10; 0 = do not wait)\n"
          "  --readers N    readers to wait for, [1, 1000] (default 1)\n"
          "  --settle S     then wait S s more before the first sample, [0, 60] (default 0). A\n"
          "                 secure reader decodes a writer's samples only once it holds the\n"
          "                 writer's keys, which may reach it after the writer saw the match;\n"
          "                 a best-effort sample sent before that is lost.\n"
          "  --linger S     stay on the domain S s after the last sample, [0, 3600] (default 0;\n"
          "                 transient-local topics replay the last sample to late readers)\n"
          "  --type-name T  register the raw type as T instead of the topic's registered type "
          "name\n"
          "                 (e.g. quad::msg::VehicleState@1: a type that matches no reader)\n"
          "stdout: samples_sent=, readers_matched=, unauthorized_participants= at exit. Exit 0 all "
          "sent, 1 too few readers "
          "matched\n"
          "within --wait or a write failed, 2 bad usage.\n" +
          quad::services::commonFlagsHelp(common),
      common);
  auto& args = startup.args();
  args.option("--topic", &topic_name);
  args.option("--kind", &kind);
  args.option("--count", &count_text);
  args.option("--rate", &rate_text);
  args.option("--seed", &seed_text);
  args.option("--vehicle", &vehicle_text);
  args.option("--wait", &wait_text);
  args.option("--linger", &linger_text);
  args.option("--type-name", &type_name);
  args.option("--readers", &readers_text);
  args.option("--settle", &settle_text);
  std::string role_text;
  args.option("--role", &role_text);
  startup.parse(argc, argv);

  const quad::services::TopicSpec* spec = findTopic(topic_name);
  if (spec == nullptr) {
    throw UsageError("--topic '" + topic_name + "': must be one of" + topics);
  }
  if (kind != "every" &&
      std::find(std::begin(kKinds), std::end(kKinds), kind) == std::end(kKinds)) {
    throw UsageError("--kind '" + kind + "': must be one of" + kinds + ", every");
  }
  auto integer = [](const std::string& flag, const std::string& text, double lo, double hi,
                    const std::string& rule) {
    const double v = quad::services::parseNumber(flag, text, lo, hi, rule);
    if (v != static_cast<double>(static_cast<uint64_t>(v))) {
      throw UsageError(flag + " '" + text + "': must be " + rule);
    }
    return static_cast<uint64_t>(v);
  };
  const uint64_t count = integer("--count", count_text, 1, 1e6, "an integer in [1, 1000000]");
  const double rate =
      quad::services::parseNumber("--rate", rate_text, 0.0, 1e5, "a rate in (0, 100000] Hz");
  if (rate <= 0.0) throw UsageError("--rate '" + rate_text + "': must be a rate in (0, 100000] Hz");
  const uint64_t seed = integer("--seed", seed_text, 0, 9e15, "an integer >= 0");
  g_vehicle = static_cast<uint32_t>(
      integer("--vehicle", vehicle_text, 0, 2147483647.0, "an integer in [0, 2^31)"));
  const double wait_s =
      quad::services::parseNumber("--wait", wait_text, 0.0, 3600.0, "seconds in [0, 3600]");
  const double linger_s =
      quad::services::parseNumber("--linger", linger_text, 0.0, 3600.0, "seconds in [0, 3600]");
  const auto readers =
      static_cast<int>(integer("--readers", readers_text, 1, 1000, "an integer in [1, 1000]"));
  const double settle_s =
      quad::services::parseNumber("--settle", settle_text, 0.0, 60.0, "seconds in [0, 60]");
  // The identity: by default the role whose permissions allow publishing the topic (an insider
  // with valid credentials); --role plays another one (refused by access control).
  using quad::services::DdsRole;
  DdsRole role =
      spec == &quad::services::kVehicleStateTopic || spec == &quad::services::kPlantReportTopic
          ? DdsRole::kPlant
      : spec == &quad::services::kSwapRequestTopic ? DdsRole::kOperator
                                                   : DdsRole::kController;
  if (!role_text.empty()) {
    const auto r = quad::services::roleOfName(role_text);
    if (!r) {
      throw UsageError("--role '" + role_text + "': allowed plant, controller, monitor, operator");
    }
    role = *r;
  }
  const quad::services::DdsOptions dds_options = quad::services::ddsOptions(startup, role);

  g_shape = shapeOf(*spec);
  if (!type_name.empty()) g_shape.type_name = type_name;
  quad::services::TopicSpec raw_spec = *spec;
  raw_spec.make_type = &makeRawType;
  quad::services::DdsNode node(dds_options, "quad_hostile",
                               quad::services::VehicleScope::of(g_vehicle));
  // The loop topics' readers may request a DEADLINE (the monitor's do): offer a 1 ms one, which
  // satisfies any they request.
  const bool loop_topic =
      spec == &quad::services::kVehicleStateTopic || spec == &quad::services::kControlCommandTopic;
  dds::DataWriter* writer =
      node.createWriter(raw_spec, quad::services::Deadline{loop_topic ? 0.001 : 0.0}, nullptr,
                        dds::StatusMask::none());

  quad::services::KeyValueSummary summary;
  int status = 0;
  if (wait_s > 0.0 && !quad::services::waitForReaders(writer, readers, wait_s)) {
    std::fprintf(stderr, "quad_hostile: fewer than %d readers of %s matched within %g s\n", readers,
                 spec->name, wait_s);
    status = 1;
  }
  if (status == 0 && settle_s > 0.0) {
    quad::services::Shutdown::waitFor(std::chrono::duration_cast<std::chrono::milliseconds>(
        std::chrono::duration<double>(settle_s)));
  }
  uint64_t sent = 0;
  if (status == 0) {
    std::mt19937_64 rng(seed);
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / rate));
    auto next = std::chrono::steady_clock::now();
    for (uint64_t i = 0; i < count && !quad::services::Shutdown::requested(); ++i) {
      const std::string this_kind =
          kind == "every" ? std::string(kKinds[i % std::size(kKinds)]) : kind;
      Bytes payload = makePayload(this_kind, g_shape, g_vehicle, &rng);
      if (!writer->write(&payload)) {
        std::fprintf(stderr, "quad_hostile: write %llu of %zu bytes on %s failed\n",
                     static_cast<unsigned long long>(i), payload.size(), spec->name);
        status = 1;
        break;
      }
      ++sent;
      next += period;
      std::this_thread::sleep_until(next);
    }
    // Reliable topics: give the readers the chance to acknowledge (best effort: no-op).
    writer->wait_for_acknowledgments(quad::services::toDuration(2.0));
    if (linger_s > 0.0) {
      quad::services::Shutdown::waitFor(std::chrono::duration_cast<std::chrono::milliseconds>(
          std::chrono::duration<double>(linger_s)));
    }
  }
  dds::PublicationMatchedStatus matched;
  writer->get_publication_matched_status(matched);
  summary.count("samples_sent", sent)
      .count("readers_matched", static_cast<uint64_t>(std::max(0, matched.current_count)))
      .count("unauthorized_participants", node.unauthorizedParticipants());
  summary.print(stdout);
  node.shutdown();
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain("quad_hostile", [&] { return run(argc, argv); });
}
