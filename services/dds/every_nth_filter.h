#pragma once
// A DDS content filter that passes every N-th cycle of the 1 kHz loop topics: the state whose
// VehicleState.seq, and the control whose ControlCommand.state_seq, is a multiple of N.
//
// Why: Fast DDS 2.9 does not implement TIME_BASED_FILTER, and a subscriber that takes every
// sample and drops most of them still costs the loop one send (and the subscriber one wake-up)
// per sample. A content filter registered in the *writer's* participant as well is evaluated by
// the writer for each matched filtered reader (writer-side filtering), so a monitor subscribed
// through it costs the loop one send per N cycles. Every service registers the factory
// (DdsNode does); a participant without it (another vendor, an older build) still delivers
// everything to the reader, which then filters on reception: same samples, more traffic.
//
// Filtering on the application seq, not on the RTPS sequence number, keeps a state and the
// control answering it together (both pass or neither), and makes the decimation independent of
// resends and of which writer (plant run, controller process) sent the sample.
//
// Filter class kEveryNthFilterClass; expression: N as a decimal integer in [1, 1000000]
// (1 = every sample); no parameters. Topics: quad::msg::VehicleState and quad::msg::ControlCommand
// only (create_content_filter refuses other types with RETCODE_BAD_PARAMETER).

#include <cstdint>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>
#include <optional>
#include <string>

namespace quad::services {

inline constexpr const char* kEveryNthFilterClass = "QUAD_EVERY_NTH_CYCLE";
inline constexpr uint64_t kMaxEveryNth = 1000000;

/// Parses a filter expression: N in [1, kMaxEveryNth], decimal digits only (surrounding spaces
/// allowed). nullopt for anything else.
std::optional<uint64_t> parseEveryNth(const char* expression);

/// Whether the cycle with this seq passes a filter of N (seq % N == 0).
inline bool everyNthPasses(uint64_t seq, uint64_t n) {
  return n <= 1 || seq % n == 0;
}

/// The factory to register (DomainParticipant::register_content_filter_factory) under
/// kEveryNthFilterClass. Stateless; one instance serves every participant of the process.
eprosima::fastdds::dds::IContentFilterFactory* everyNthFilterFactory();

}  // namespace quad::services
