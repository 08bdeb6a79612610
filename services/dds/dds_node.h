#pragma once

// RAII wrapper of one DDS participant with one publisher and one subscriber, created from the
// XML profiles of deploy/dds/quad_qos.xml. Every service owns exactly one DdsNode.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "services/dds/control_writers.h"
#include "services/dds/guarded_type.h"
#include "services/dds/participant_admission.h"
#include "services/dds/security.h"
#include "services/dds/topics.h"
#include "services/runtime/startup.h"

namespace quad::services {

/// The admission of a validated system config's discovery section.
ParticipantAdmission admissionOf(const config::DiscoveryConfig& discovery);

/// Where a process finds its DDS domain, QoS profiles and DDS-Security identity: flag, else
/// environment, else default.
struct DdsOptions {
  int domain_id = 0;          ///< [0, 232] (RTPS port mapping limit)
  std::string profiles_file;  ///< Fast DDS XML profiles file
  DdsRole role = DdsRole::kMonitor;  ///< the identity taken from the keystore
  /// DDS-Security keystore directory (deploy/make_keystore.sh); empty: without DDS-Security,
  /// only when asked for explicitly (--insecure, $QUAD_DDS_INSECURE=1).
  std::string keystore;
  ParticipantAdmission admission;  ///< set from the system config by the services
  bool secure() const { return !keystore.empty(); }
};

/// Environment variable names read by resolveDdsOptions.
inline constexpr const char* kDomainEnv = "QUAD_DDS_DOMAIN";
inline constexpr const char* kProfilesEnv = "QUAD_DDS_PROFILES";
inline constexpr const char* kKeystoreEnv = kKeystoreEnvVar;
inline constexpr const char* kInsecureEnv = kInsecureEnvVar;

/// The vehicles a participant's topics are scoped to (its publisher's and subscriber's DDS
/// partition, security.h): one vehicle, or every vehicle (a monitor of a fleet, test tools).
struct VehicleScope {
  std::optional<uint32_t> vehicle_id;  ///< nullopt: every vehicle
  static VehicleScope of(uint32_t id) { return {id}; }
  static VehicleScope every() { return {std::nullopt}; }
  /// The partition name or expression of the scope.
  std::string partition() const {
    return vehicle_id ? vehiclePartition(*vehicle_id) : std::string(kEveryVehiclePartition);
  }
};

/// Thrown for a DDS entity that cannot be created, a profile that does not exist or does not
/// load. what() names the entity, the profile and the file.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Resolves the options of a participant of `role`: `domain_flag` / `profiles_flag` (empty = not
/// given), else $QUAD_DDS_DOMAIN / $QUAD_DDS_PROFILES, else domain 0 and the profiles file
/// installed beside the sources (deploy/dds/quad_qos.xml). Loads the profiles file into Fast
/// DDS. DDS-Security: `insecure_flag`, else `keystore_flag`, else $QUAD_DDS_INSECURE=1, else
/// $QUAD_DDS_KEYSTORE; none of them is an error (security is on by default and needs a
/// keystore). The keystore's files of `role` are checked (checkKeystore). Throws
/// std::invalid_argument for a domain that is not an integer in [0, 232], a profiles file that
/// is a directory, is not readable, does not load as Fast DDS XML (garbage, empty, binary) or
/// lacks the participant profile, both --keystore and --insecure, no keystore, or a
/// $QUAD_DDS_INSECURE other than 0 or 1, naming the source (flag or environment) of the bad
/// value; KeystoreError for a bad keystore file, naming the file.
DdsOptions resolveDdsOptions(DdsRole role, const std::string& domain_flag,
                             const std::string& profiles_flag, const std::string& keystore_flag = "",
                             bool insecure_flag = false);

/// The DDS options of an executable of `role` from its --domain / --profiles / --keystore /
/// --insecure flags (startup.h), with Fast DDS's own log messages routed to stderr (stdout
/// carries the key=value summary). Throws UsageError naming the flag, variable or keystore file
/// of a bad value.
DdsOptions ddsOptions(const Startup& startup, DdsRole role);
/// The same, with the admission of `config`'s discovery section.
DdsOptions ddsOptions(const Startup& startup, DdsRole role, const config::SystemConfig& config);

/// The participant USER_DATA prefix that carries the IDL contract hash: "quad-idl=<hash>".
inline constexpr const char* kContractUserDataPrefix = "quad-idl=";

/// The participant property that sets how long DomainParticipant::ignore_participant ignores
/// a participant [s] (Fast DDS patch 0014; without the property, for good).
inline constexpr const char* kIgnoredParticipantHoldProperty = "quad.ignored_participant.hold_s";

/// The contract hash in a participant's USER_DATA ("quad-idl=<hash>"); empty if it has none.
std::string contractOfUserData(const std::vector<eprosima::fastrtps::rtps::octet>& user_data);

/// What a node dropped or refused from remote participants, shared by the node, its types and
/// its discovery listener, so that it can be read after the node is gone. Thread-safe.
class DdsInputCounters {
 public:
  /// The malformed-sample counter of `topic` (made on first use).
  std::shared_ptr<MalformedSampleCounter> topicCounter(const std::string& topic);
  /// Samples dropped as malformed, summed over the topics.
  uint64_t malformedSamples() const;
  /// Remote participants discovered with another IDL contract than this build's: ignored.
  uint64_t contractMismatches() const { return contract_mismatches_.load(); }
  void countContractMismatch() { contract_mismatches_.fetch_add(1); }
  /// Remote participants discovered without any IDL contract (another vendor's tool): accepted.
  uint64_t withoutContract() const { return without_contract_.load(); }
  void countWithoutContract() { without_contract_.fetch_add(1); }
  /// Remote participants that failed DDS-Security authentication (no identity of this
  /// keystore's CA, expired, or refused by the permissions): never matched.
  uint64_t unauthorizedParticipants() const { return unauthorized_.load(); }
  void countUnauthorized() { unauthorized_.fetch_add(1); }
  /// Remote participants of a secure node that left or were dropped before they authenticated
  /// (a handshake that never completed: a foreign-CA participant that did not answer, or one
  /// gone before the exchange ended). Not counted in unauthorizedParticipants().
  uint64_t leftUnauthenticated() const { return left_unauthenticated_.load(); }
  void countLeftUnauthenticated() { left_unauthenticated_.fetch_add(1); }
  /// Discoveries of remote participants refused by the admission limit (ParticipantAdmission):
  /// each ignored for the hold, a participant counted again at each refused rediscovery.
  uint64_t rateLimited() const { return rate_limited_.load(); }
  void countRateLimited() { rate_limited_.fetch_add(1); }
  /// Discoveries of remote participants of any kind (refused, ignored and foreign ones too):
  /// zero means this node's discovery traffic reaches nobody, or nobody else runs.
  uint64_t participantsDiscovered() const { return discovered_.load(); }
  void countDiscovered() { discovered_.fetch_add(1); }

 private:
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<MalformedSampleCounter>> topics_;  // one per topic (<= 5 + tests)
  std::atomic<uint64_t> contract_mismatches_{0};
  std::atomic<uint64_t> without_contract_{0};
  std::atomic<uint64_t> unauthorized_{0};
  std::atomic<uint64_t> left_unauthenticated_{0};
  std::atomic<uint64_t> rate_limited_{0};
  std::atomic<uint64_t> discovered_{0};
};

/// How a participant of `wire` on `domain_id` finds the others, for messages: the discovery
/// protocol, the metatraffic locators (Fast DDS's default when none is configured: multicast
/// 239.255.0.1 on port 7400 + 250 * domain and unicast on every interface; configured unicast
/// locators alone mean no multicast) and the initial peers (default: the multicast group).
std::string describeDiscovery(const eprosima::fastdds::dds::WireProtocolConfigQos& wire,
                              int domain_id);

/// How long a node waits for its first remote participant before it warns that it is alone.
inline constexpr double kAloneWarningAfterS = 5.0;

/// Deadline of a topic [s]; <= 0 or infinite means none.
struct Deadline {
  double period_s = 0.0;
};

/// Who a controller's control writer is: its OWNERSHIP_STRENGTH (exclusive ownership of
/// quad/control_command, deploy/dds/quad_qos.xml) and the identity carried in its USER_DATA
/// (control_writers.h), which every other node's discovery reads.
struct ControlWriterOffer {
  std::string name;  ///< controller instance name, <= kMaxControllerNameLength characters
  uint32_t vehicle_id = 0;
  uint32_t strength = 0;
};

/// A writer's id (GUID) as a WriterId; SampleInfo::publication_handle holds the same bytes.
WriterId writerIdOf(const eprosima::fastrtps::rtps::GUID_t& guid);
WriterId writerIdOf(const eprosima::fastrtps::rtps::InstanceHandle_t& handle);

class DdsNode {
 public:
  /// Loads the profiles file and creates the participant (profile quad_participant) on the
  /// domain, named `name` in discovery, with USER_DATA "quad-idl=<contract>" (default: this
  /// build's kIdlContractHash; another value only for tests that play an other build), with
  /// DDS-Security's builtin plugins and the options' role identity when options.secure(), and
  /// its publisher and subscriber in the partition of `scope`. A remote participant whose
  /// USER_DATA names another contract is ignored (DomainParticipant::ignore_participant, Fast
  /// DDS patch 0009: none of its endpoints is matched; for options.admission's hold, patch
  /// 0014, then checked again at its next announcement), logged (rate-limited, both contracts
  /// named) and counted (contractMismatches()). One that names none (another vendor's tool) is
  /// accepted, logged at info level and counted (withoutContract()). Every other newcomer passes
  /// options.admission's limit (participant_admission.h) or is ignored for the hold, logged
  /// (rate-limited) and counted (participantsRateLimited()). Throws DdsError.
  DdsNode(const DdsOptions& options, const std::string& name, VehicleScope scope,
          std::string_view contract = msg::kIdlContractHash);
  ~DdsNode();
  DdsNode(const DdsNode&) = delete;
  DdsNode& operator=(const DdsNode&) = delete;

  /// Registers the topic's type (once) and creates or returns the topic.
  eprosima::fastdds::dds::Topic* topic(const TopicSpec& spec);

  /// Creates a writer of the topic from its writer profile, with `deadline` on top when given.
  /// The listener must outlive the node (or be detached before its destruction). Throws
  /// DdsError.
  eprosima::fastdds::dds::DataWriter* createWriter(
      const TopicSpec& spec, Deadline deadline = {},
      eprosima::fastdds::dds::DataWriterListener* listener = nullptr,
      const eprosima::fastdds::dds::StatusMask& mask = eprosima::fastdds::dds::StatusMask::all());
  /// Creates the control writer of a controller (kControlCommandTopic's writer profile, exclusive
  /// ownership) with `offer`'s strength and identity, and registers it as this node's own in
  /// controlWriters(), reporting (logging) a conflict with a writer already discovered. Throws
  /// DdsError.
  eprosima::fastdds::dds::DataWriter* createControlWriter(
      const ControlWriterOffer& offer, Deadline deadline,
      eprosima::fastdds::dds::DataWriterListener* listener,
      const eprosima::fastdds::dds::StatusMask& mask);
  /// Creates a reader of the topic from its reader profile. every_nth > 1 (vehicle_state and
  /// control_command only) reads the samples of every n-th cycle only, filtered by the writers
  /// (services/dds/every_nth_filter.h), which then send this reader one sample in n. Throws
  /// DdsError (also for every_nth outside [1, kMaxEveryNth] or another topic).
  eprosima::fastdds::dds::DataReader* createReader(
      const TopicSpec& spec, Deadline deadline = {},
      eprosima::fastdds::dds::DataReaderListener* listener = nullptr,
      const eprosima::fastdds::dds::StatusMask& mask = eprosima::fastdds::dds::StatusMask::all(),
      uint64_t every_nth = 1);

  /// Removes the listeners and deletes every entity; called by the destructor. After it, no
  /// listener callback runs. Safe to call twice.
  void shutdown();

  /// Samples dropped as malformed on this node's topics (services/dds/guarded_type.h).
  uint64_t malformedSamples() const { return counters_->malformedSamples(); }
  /// Remote participants of another IDL contract, ignored (see the constructor).
  uint64_t contractMismatches() const { return counters_->contractMismatches(); }
  /// Remote participants without an IDL contract, accepted (see the constructor).
  uint64_t withoutContract() const { return counters_->withoutContract(); }
  /// The control writers of quad/control_command this node has discovered (and its own, if it
  /// created one), with their strengths; conflicts of equal strength for one vehicle are logged
  /// as warnings naming both controllers and counted. Readable after the node is destroyed.
  std::shared_ptr<const ControlWriterRegistry> controlWriters() const { return control_writers_; }
  /// Remote participants refused by DDS-Security authentication (logged, rate-limited).
  uint64_t unauthorizedParticipants() const { return counters_->unauthorizedParticipants(); }
  /// Remote participants that left before they authenticated (secure nodes only; logged,
  /// rate-limited): DdsInputCounters::leftUnauthenticated.
  uint64_t participantsLeftUnauthenticated() const { return counters_->leftUnauthenticated(); }
  /// Discoveries refused by the admission limit (DdsInputCounters::rateLimited).
  uint64_t participantsRateLimited() const { return counters_->rateLimited(); }
  /// Remote participants discovered so far, of any kind (DdsInputCounters).
  uint64_t participantsDiscovered() const { return counters_->participantsDiscovered(); }
  /// describeDiscovery() of this node's participant.
  const std::string& discoverySettings() const { return discovery_settings_; }
  /// For a message about a peer that did not answer: empty once any remote participant was
  /// discovered; before that, that none was and how this node discovers (the network, not the
  /// domain or the keystore, is then the first suspect). Starts with "; ", no final stop.
  std::string aloneHint() const;
  /// These counts, readable after the node is destroyed.
  std::shared_ptr<const DdsInputCounters> inputCounters() const { return counters_; }

  int domainId() const { return options_.domain_id; }
  const VehicleScope& scope() const { return scope_; }
  const DdsOptions& options() const { return options_; }
  eprosima::fastdds::dds::DomainParticipant* participant() { return participant_; }

 private:
  eprosima::fastdds::dds::TopicDescription* everyNthCycle(eprosima::fastdds::dds::Topic* topic,
                                                          uint64_t n);

  class ContractListener;
  /// Why an entity may have been refused, for its error message.
  std::string refusalHint() const;
  /// Waits kAloneWarningAfterS (or until shutdown) and warns once if no remote participant was
  /// discovered by then, naming the discovery settings.
  void watchForCompany();

  DdsOptions options_;
  VehicleScope scope_;
  std::shared_ptr<DdsInputCounters> counters_;
  std::shared_ptr<ControlWriterRegistry> control_writers_;
  std::unique_ptr<ContractListener> contract_listener_;  // outlives participant_
  std::string discovery_settings_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  // The alone warning's thread (watchForCompany), stopped by shutdown().
  std::mutex company_mutex_;
  std::condition_variable company_cv_;
  bool company_stop_ = false;
  std::thread company_watch_;
};

/// Waits until `writer` has at least `count` matched readers, polling every 5 ms, at most
/// timeout_s. Returns whether it has.
bool waitForReaders(eprosima::fastdds::dds::DataWriter* writer, int count, double timeout_s);
/// Same for a reader's matched writers.
bool waitForWriters(eprosima::fastdds::dds::DataReader* reader, int count, double timeout_s);

/// [s] to a DDS duration (nanoseconds rounded). seconds >= 0, finite.
eprosima::fastrtps::Duration_t toDuration(double seconds);

/// DDS time (SampleInfo timestamps) to [ns since the Unix epoch].
int64_t toNanoseconds(const eprosima::fastrtps::rtps::Time_t& t);
/// [ns since the Unix epoch] to a DDS time (a source timestamp); ns >= 0.
eprosima::fastrtps::Time_t toDdsTime(int64_t ns);

}  // namespace quad::services
