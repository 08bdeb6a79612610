#pragma once

// The topic contract in code: every topic's name, its IDL type (idl/*.idl) and the QoS profiles
// of its writers and readers (deploy/dds/quad_qos.xml). Services and tests create their writers
// and readers from these entries (DdsNode::createWriter / createReader), never from literals.

#include <array>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include "idl/contract_version.h"
#include "idl/control_commandPubSubTypes.h"
#include "idl/controller_swapPubSubTypes.h"
#include "idl/plant_reportPubSubTypes.h"
#include "idl/vehicle_statePubSubTypes.h"
#include "services/dds/guarded_type.h"

namespace quad::services {

struct TopicSpec {
  const char* name;            ///< DDS topic name
  const char* type;            ///< IDL type (module::struct)
  const char* writer_profile;  ///< data_writer profile in quad_qos.xml
  const char* reader_profile;  ///< data_reader profile in quad_qos.xml
  /// A new guarded PubSubType (services/dds/guarded_type.h) of the IDL type of `spec`, registered
  /// under the bare IDL name spec.type (what every DDS vendor's IDL compiler names it), counting its malformed samples into `counter` (null: its own).
  /// DdsNode registers it once per participant.
  eprosima::fastdds::dds::TopicDataType* (*make_type)(
      const TopicSpec& spec, std::shared_ptr<MalformedSampleCounter> counter);
};

template <class PubSubType>
eprosima::fastdds::dds::TopicDataType* makeTopicType(
    const TopicSpec& spec, std::shared_ptr<MalformedSampleCounter> counter) {
  return new GuardedPubSubType<PubSubType>(spec.name, spec.type, std::move(counter));
}

// Rates: state and control once per loop cycle (loop.rate_hz); the plant report every
// plant.report_period_ms; the controller status on every change and every
// controller.status_period_ms; swap requests when an operator sends one.
inline constexpr TopicSpec kVehicleStateTopic{"quad/vehicle_state", "quad::msg::VehicleState",
                                              "state_writer", "state_reader",
                                              &makeTopicType<msg::VehicleStatePubSubType>};
inline constexpr TopicSpec kControlCommandTopic{"quad/control_command", "quad::msg::ControlCommand",
                                                "control_writer", "control_reader",
                                                &makeTopicType<msg::ControlCommandPubSubType>};
inline constexpr TopicSpec kSwapRequestTopic{"quad/swap_request", "quad::msg::SwapRequest",
                                             "swap_writer", "swap_reader",
                                             &makeTopicType<msg::SwapRequestPubSubType>};
inline constexpr TopicSpec kControllerStatusTopic{
    "quad/controller_status", "quad::msg::ControllerStatus", "status_writer", "status_reader",
    &makeTopicType<msg::ControllerStatusPubSubType>};
inline constexpr TopicSpec kPlantReportTopic{"quad/plant_report", "quad::msg::PlantReport",
                                             "report_writer", "report_reader",
                                             &makeTopicType<msg::PlantReportPubSubType>};

inline constexpr std::array<const TopicSpec*, 5> kTopics = {
    &kVehicleStateTopic, &kControlCommandTopic, &kSwapRequestTopic, &kControllerStatusTopic,
    &kPlantReportTopic};

/// The participant profile in quad_qos.xml.
inline constexpr const char* kParticipantProfile = "quad_participant";

}  // namespace quad::services
