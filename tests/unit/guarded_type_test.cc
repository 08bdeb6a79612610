// The guarded topic types (services/dds/guarded_type.h) on hostile payloads, without DDS: every
// malformed kind is refused (false, never an exception) and counted exactly once, a valid
// sample after a malformed one decodes, and the reception decode that Fast DDS follows with
// getKey() is not counted a second time on take.
#include "services/dds/guarded_type.h"

#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "idl/control_commandPubSubTypes.h"
#include "idl/controller_swapPubSubTypes.h"
#include "idl/plant_reportPubSubTypes.h"
#include "idl/vehicle_statePubSubTypes.h"
#include "services/dds/topics.h"

namespace quad::services {
namespace {

using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

using StateType = GuardedPubSubType<msg::VehicleStatePubSubType>;

// A payload holding exactly `bytes`, in a buffer with room for any VehicleState sample.
SerializedPayload_t payloadOf(const std::vector<uint8_t>& bytes) {
  SerializedPayload_t p(static_cast<uint32_t>(bytes.size() + 1024));
  if (!bytes.empty()) std::memcpy(p.data, bytes.data(), bytes.size());
  p.length = static_cast<uint32_t>(bytes.size());
  return p;
}

std::vector<uint8_t> header() {
  return {0x00, 0x01, 0x00, 0x00};
}

void putU32(std::vector<uint8_t>* b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

template <class Type, class Msg>
SerializedPayload_t valid(Type& type, Msg& msg) {
  SerializedPayload_t p(type.m_typeSize);
  EXPECT_TRUE(type.serialize(&msg, &p));
  return p;
}

TEST(GuardedType, EveryMalformedKindIsRefusedAndCountedOnce) {
  StateType type("quad/vehicle_state");
  msg::VehicleState out;
  std::vector<uint8_t> bad_encapsulation = {0x00, 0xFF, 0x00, 0x00};
  bad_encapsulation.resize(100, 0);
  std::vector<uint8_t> truncated = header();
  truncated.resize(10, 0);
  std::vector<uint8_t> oversized = header();
  oversized.resize(type.m_typeSize + 64, 0);
  std::vector<uint8_t> huge = header();
  putU32(&huge, 1);
  putU32(&huge, 0xFFFFFFF0u);
  huge.resize(40, 0x41);
  const std::vector<std::vector<uint8_t>> kinds = {
      bad_encapsulation, truncated, oversized, huge, {}, {0x00, 0x01}, {0xFF, 0xFF, 0xFF, 0xFF}};
  uint64_t expected = 0;
  for (const auto& bytes : kinds) {
    SerializedPayload_t p = payloadOf(bytes);
    bool ok = true;
    EXPECT_NO_THROW(ok = type.deserialize(&p, &out)) << bytes.size() << " bytes";
    EXPECT_FALSE(ok) << bytes.size() << " bytes";
    EXPECT_EQ(type.counter()->count(), ++expected);
  }
  // A valid sample afterwards decodes and is not counted.
  msg::VehicleStatePubSubType plain;
  msg::VehicleState in;
  in.vehicle_id(7);
  in.seq(42);
  SerializedPayload_t p = valid(plain, in);
  ASSERT_TRUE(type.deserialize(&p, &out));
  EXPECT_EQ(out.seq(), 42u);
  EXPECT_EQ(type.counter()->count(), expected);
}

TEST(GuardedType, AStringOrSequenceLongerThanThePayloadIsRefused) {
  GuardedPubSubType<msg::SwapRequestPubSubType> swap("quad/swap_request");
  msg::SwapRequest request;
  std::vector<uint8_t> long_string = header();
  putU32(&long_string, 1);
  long_string.resize(4 + 16, 0);
  putU32(&long_string, 2001);
  long_string.insert(long_string.end(), 2000, 'A');
  long_string.push_back(0);
  SerializedPayload_t p1 = payloadOf(long_string);
  EXPECT_FALSE(swap.deserialize(&p1, &request));
  GuardedPubSubType<msg::PlantReportPubSubType> report("quad/plant_report");
  msg::PlantReport r;
  std::vector<uint8_t> huge = header();
  putU32(&huge, 1);
  huge.resize(4 + 16, 0);
  putU32(&huge, 0xFFFFFFF0u);
  huge.resize(huge.size() + 64, 0);
  SerializedPayload_t p2 = payloadOf(huge);
  EXPECT_FALSE(report.deserialize(&p2, &r));
  EXPECT_EQ(swap.counter()->count() + report.counter()->count(), 2u);
}

// Fast DDS's reception path for a keyed topic without an inline key hash: decode into its key
// object, getKey() on it, and later the take decodes the same payload into the user's sample.
TEST(GuardedType, TheReceptionDecodeAndTheTakeOfOneSampleCountOnce) {
  StateType type("quad/vehicle_state");
  msg::VehicleState key_object, user_sample;
  std::vector<uint8_t> bytes = {0x00, 0xFF, 0x00, 0x00};
  bytes.resize(100, 0);
  SerializedPayload_t p = payloadOf(bytes);
  InstanceHandle_t handle;
  for (int round = 1; round <= 3; ++round) {
    EXPECT_FALSE(type.deserialize(&p, &key_object));
    EXPECT_TRUE(type.getKey(&key_object, &handle));  // always a key: the sample stays bounded
    EXPECT_TRUE(handle.isDefined());
    EXPECT_FALSE(type.deserialize(&p, &user_sample));
    EXPECT_EQ(type.counter()->count(), static_cast<uint64_t>(round));
  }
  // The same buffer received again without a take in between (the sample was replaced in a
  // keep-last history): a new sample, counted.
  EXPECT_FALSE(type.deserialize(&p, &key_object));
  type.getKey(&key_object, &handle);
  EXPECT_FALSE(type.deserialize(&p, &key_object));
  type.getKey(&key_object, &handle);
  EXPECT_EQ(type.counter()->count(), 5u);
  // Reused for a valid sample: decoded, nothing counted, and its later failure counts again.
  msg::VehicleStatePubSubType plain;
  msg::VehicleState in;
  SerializedPayload_t good = valid(plain, in);
  ASSERT_LE(good.length, p.max_size);
  std::memcpy(p.data, good.data, good.length);
  p.length = good.length;
  EXPECT_TRUE(type.deserialize(&p, &key_object));
  EXPECT_TRUE(type.deserialize(&p, &user_sample));
  EXPECT_EQ(type.counter()->count(), 5u);
}

TEST(GuardedType, TryDeserializeNamesTheReasonAndCountsNothing) {
  GuardedPubSubType<msg::ControlCommandPubSubType> type("quad/control_command");
  msg::ControlCommand c;
  std::vector<uint8_t> bytes = {0x00, 0xFF, 0x00, 0x00};
  bytes.resize(60, 0);
  SerializedPayload_t p = payloadOf(bytes);
  std::string reason;
  EXPECT_FALSE(type.tryDeserialize(&p, &c, &reason));
  EXPECT_NE(reason.find("encapsulation"), std::string::npos) << reason;
  EXPECT_EQ(type.counter()->count(), 0u);
}

TEST(GuardedType, TheTopicTableMakesGuardedTypesNamedAsFastddsgenNamesThem) {
  for (const TopicSpec* spec : kTopics) {
    auto counter = std::make_shared<MalformedSampleCounter>(spec->name);
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type(spec->make_type(*spec, counter));
    auto* guarded = dynamic_cast<GuardedType*>(type.get());
    ASSERT_NE(guarded, nullptr) << spec->name;
    EXPECT_EQ(guarded->counter(), counter);
    EXPECT_EQ(std::string(type->getName()), spec->type);
  }
  EXPECT_EQ(std::string(kVehicleStateTopic.type), msg::VehicleStatePubSubType().getName());
  EXPECT_EQ(std::string(kControlCommandTopic.type), msg::ControlCommandPubSubType().getName());
  EXPECT_EQ(std::string(kSwapRequestTopic.type), msg::SwapRequestPubSubType().getName());
  EXPECT_EQ(std::string(kControllerStatusTopic.type), msg::ControllerStatusPubSubType().getName());
  EXPECT_EQ(std::string(kPlantReportTopic.type), msg::PlantReportPubSubType().getName());
}

}  // namespace
}  // namespace quad::services
