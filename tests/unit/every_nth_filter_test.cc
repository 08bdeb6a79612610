// The every-n-th-cycle content filter (services/dds/every_nth_filter.h): the expression
// grammar, the factory's refusals, and evaluate() on real serialized samples of both loop types.
#include "services/dds/every_nth_filter.h"

#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "idl/control_commandPubSubTypes.h"
#include "idl/controller_swapPubSubTypes.h"
#include "idl/vehicle_statePubSubTypes.h"

namespace quad::services {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;
using eprosima::fastrtps::types::ReturnCode_t;

TEST(EveryNthFilter, ParsesADecimalNInItsRangeOnly) {
  EXPECT_EQ(parseEveryNth("10"), std::optional<uint64_t>(10));
  EXPECT_EQ(parseEveryNth(" 1 "), std::optional<uint64_t>(1));
  EXPECT_EQ(parseEveryNth("1000000"), std::optional<uint64_t>(kMaxEveryNth));
  for (const char* bad : {"", "0", "-3", "1000001", "99999999999999999999999", "10 x", "1.5",
                          "seq % 10 = 0", "%0"}) {
    EXPECT_FALSE(parseEveryNth(bad).has_value()) << "'" << bad << "'";
  }
  EXPECT_FALSE(parseEveryNth(nullptr).has_value());
}

template <class PubSub, class Msg>
std::unique_ptr<SerializedPayload_t> serialize(PubSub& type, Msg& msg) {
  auto payload = std::make_unique<SerializedPayload_t>(type.m_typeSize);
  EXPECT_TRUE(type.serialize(&msg, payload.get()));
  return payload;
}

class Filter {
 public:
  Filter(dds::TopicDataType& type, const char* expression) {
    dds::LoanableSequence<const char*> none;
    result_ = everyNthFilterFactory()->create_content_filter(
        kEveryNthFilterClass, type.getName(), &type, expression, none, filter_);
  }
  ~Filter() {
    if (filter_ != nullptr) {
      everyNthFilterFactory()->delete_content_filter(kEveryNthFilterClass, filter_);
    }
  }
  ReturnCode_t result() const { return result_; }
  bool passes(const SerializedPayload_t& payload) const {
    return filter_->evaluate(payload, dds::IContentFilter::FilterSampleInfo{},
                             eprosima::fastrtps::rtps::GUID_t{});
  }

 private:
  dds::IContentFilter* filter_ = nullptr;
  ReturnCode_t result_ = ReturnCode_t::RETCODE_ERROR;
};

// GIVEN a filter of 10 on each loop type WHEN samples of cycles 0..35 are evaluated THEN exactly
// the multiples of 10 pass, for the state by seq and for the control by the state it answers.
TEST(EveryNthFilter, PassesTheCyclesWhoseSeqIsAMultipleOfN) {
  msg::VehicleStatePubSubType state_type;
  msg::ControlCommandPubSubType control_type;
  Filter state_filter(state_type, "10");
  Filter control_filter(control_type, "10");
  ASSERT_EQ(state_filter.result(), ReturnCode_t::RETCODE_OK);
  ASSERT_EQ(control_filter.result(), ReturnCode_t::RETCODE_OK);
  std::vector<uint64_t> states_passed, controls_passed;
  for (uint64_t seq = 0; seq < 36; ++seq) {
    msg::VehicleState s;
    s.vehicle_id(3);
    s.seq(seq);
    s.x()[6] = 0.1 * static_cast<double>(seq);
    if (state_filter.passes(*serialize(state_type, s))) states_passed.push_back(seq);
    msg::ControlCommand c;
    c.vehicle_id(3);
    c.state_seq(seq);
    c.cycle(seq + 100);  // not the field the filter reads
    if (control_filter.passes(*serialize(control_type, c))) controls_passed.push_back(seq);
  }
  const std::vector<uint64_t> expected = {0, 10, 20, 30};
  EXPECT_EQ(states_passed, expected);
  EXPECT_EQ(controls_passed, expected);
}

TEST(EveryNthFilter, OnePassesEverySample) {
  msg::VehicleStatePubSubType type;
  Filter filter(type, "1");
  ASSERT_EQ(filter.result(), ReturnCode_t::RETCODE_OK);
  for (uint64_t seq : {1u, 7u, 12345u}) {
    msg::VehicleState s;
    s.seq(seq);
    EXPECT_TRUE(filter.passes(*serialize(type, s)));
  }
}

TEST(EveryNthFilter, TheFactoryRefusesBadExpressionsParametersAndTypes) {
  msg::VehicleStatePubSubType state_type;
  EXPECT_EQ(Filter(state_type, "0").result(), ReturnCode_t::RETCODE_BAD_PARAMETER);
  EXPECT_EQ(Filter(state_type, "seq > 3").result(), ReturnCode_t::RETCODE_BAD_PARAMETER);
  msg::SwapRequestPubSubType swap_type;
  EXPECT_EQ(Filter(swap_type, "10").result(), ReturnCode_t::RETCODE_BAD_PARAMETER);

  dds::IContentFilter* f = nullptr;
  dds::LoanableSequence<const char*> one;
  one.length(1);
  one[0] = "3";
  EXPECT_EQ(everyNthFilterFactory()->create_content_filter(kEveryNthFilterClass,
                                                            state_type.getName(), &state_type,
                                                            "10", one, f),
            ReturnCode_t::RETCODE_BAD_PARAMETER);
  dds::LoanableSequence<const char*> none;
  EXPECT_EQ(everyNthFilterFactory()->create_content_filter("DDSSQL", state_type.getName(),
                                                            &state_type, "10", none, f),
            ReturnCode_t::RETCODE_BAD_PARAMETER);
  EXPECT_EQ(f, nullptr);
}

}  // namespace
}  // namespace quad::services
