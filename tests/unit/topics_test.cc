// The topic contract in code (services/dds/topics.h) against the IDL and the QoS profiles: every
// topic's type is the IDL type it names, and the installed deploy/dds/quad_qos.xml has its writer
// and reader profiles (a writer and a reader of every topic can be made from them).
#include "services/dds/topics.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "services/dds/dds_node.h"

namespace quad::services {
namespace {

namespace dds = eprosima::fastdds::dds;

TEST(Topics, EveryTopicHasAUniqueNameAndTheIdlTypeItNames) {
  std::set<std::string> names;
  for (const TopicSpec* spec : kTopics) {
    EXPECT_TRUE(names.insert(spec->name).second) << spec->name;
    dds::TypeSupport type(spec->make_type(*spec, nullptr));
    // The registered name is the bare IDL name, as every vendor's IDL compiler names the type
    // (the contract travels in the participant USER_DATA, dds_node.h).
    EXPECT_EQ(type.get_type_name(), spec->type) << spec->name;
    EXPECT_EQ(std::string(msg::kIdlContractHash).size(), 16u);
  }
}

TEST(Topics, TheQosProfilesFileHasTheWriterAndReaderProfilesOfEveryTopic) {
  // GIVEN the installed profiles on a domain of this test's own
  // Without DDS-Security: one participant here writes and reads every topic, which no single
  // role's permissions allow (the permissions are tested by security_test).
  DdsNode node(resolveDdsOptions(DdsRole::kMonitor, "211", "", "", /*insecure_flag=*/true),
               "topics_test", VehicleScope::of(1));
  for (const TopicSpec* spec : kTopics) {
    // WHEN a writer and a reader of the topic are made from its profiles THEN both exist
    EXPECT_NE(node.createWriter(*spec), nullptr) << spec->name;
    EXPECT_NE(node.createReader(*spec), nullptr) << spec->name;
  }
}

TEST(Topics, AnEveryNthReaderExistsForTheLoopTopicsOnly) {
  DdsNode node(resolveDdsOptions(DdsRole::kMonitor, "212", "", "", /*insecure_flag=*/true),
               "topics_test", VehicleScope::of(1));
  EXPECT_NE(node.createReader(kVehicleStateTopic, {}, nullptr, dds::StatusMask::all(), 10),
            nullptr);
  EXPECT_NE(node.createReader(kControlCommandTopic, {}, nullptr, dds::StatusMask::all(), 10),
            nullptr);
  EXPECT_THROW(node.createReader(kPlantReportTopic, {}, nullptr, dds::StatusMask::all(), 10),
               DdsError);
  EXPECT_THROW(node.createReader(kVehicleStateTopic, {}, nullptr, dds::StatusMask::all(), 0),
               DdsError);
}

}  // namespace
}  // namespace quad::services
