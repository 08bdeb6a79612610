// libFuzzer target: the deserialisation of every topic type exactly as a DataReader runs it:
// the type object the topic table (services/dds/topics.h) registers, fed an arbitrary payload.
// The first input byte picks the topic, the rest is the serialized payload (CDR encapsulation
// header included). Contract: deserialize() returns true or false and never throws or reads out
// of bounds; a sample it accepts serializes again within the type's maximum size.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <memory>

#include "services/dds/topics.h"

namespace {

using eprosima::fastdds::dds::TopicDataType;
using eprosima::fastrtps::rtps::SerializedPayload_t;

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "topic type contract violated: %s\n", what);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const auto& topics = quad::services::kTopics;
  static std::unique_ptr<TopicDataType> types[topics.size()];
  const std::size_t index = data[0] % topics.size();
  if (!types[index]) types[index].reset(topics[index]->make_type(*topics[index], nullptr));
  TopicDataType& type = *types[index];

  SerializedPayload_t payload(static_cast<uint32_t>(size - 1));
  if (size > 1) std::memcpy(payload.data, data + 1, size - 1);
  payload.length = static_cast<uint32_t>(size - 1);

  void* sample = type.createData();
  if (type.deserialize(&payload, sample)) {
    SerializedPayload_t out(type.m_typeSize);
    check(type.serialize(sample, &out), "an accepted sample serializes again");
    check(out.length <= type.m_typeSize, "within the type's maximum size");
  }
  type.deleteData(sample);
  return 0;
}
