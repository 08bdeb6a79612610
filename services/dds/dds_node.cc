#include "services/dds/dds_node.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>
#include <system_error>
#include <thread>

#include "services/dds/every_nth_filter.h"
#include "services/dds/log_consumer.h"
#include "services/dds/pending_authentications.h"
#include "services/runtime/clock.h"
#include "services/runtime/rate_limit.h"

namespace quad::services {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

int parseDomain(const std::string& text, const std::string& source) {
  std::size_t used = 0;
  long value = -1;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || value < 0 || value > 232) {
    throw std::invalid_argument(source + " = '" + text +
                                "': the DDS domain id must be an integer in [0, 232]");
  }
  return static_cast<int>(value);
}

bool hasDeadline(Deadline d) {
  return d.period_s > 0.0 && std::isfinite(d.period_s);
}

}  // namespace

DdsOptions resolveDdsOptions(DdsRole role, const std::string& domain_flag,
                             const std::string& profiles_flag, const std::string& keystore_flag,
                             bool insecure_flag) {
  DdsOptions options;
  options.role = role;
  const char* env_domain = std::getenv(kDomainEnv);
  if (!domain_flag.empty()) {
    options.domain_id = parseDomain(domain_flag, "--domain");
  } else if (env_domain != nullptr && *env_domain != '\0') {
    options.domain_id = parseDomain(env_domain, std::string("$") + kDomainEnv);
  }
  const char* env_profiles = std::getenv(kProfilesEnv);
  std::string source;
  if (!profiles_flag.empty()) {
    options.profiles_file = profiles_flag;
    source = "--profiles";
  } else if (env_profiles != nullptr && *env_profiles != '\0') {
    options.profiles_file = env_profiles;
    source = std::string("$") + kProfilesEnv;
  } else {
    options.profiles_file = QUAD_DEFAULT_PROFILES_FILE;
    source = "default profiles file";
  }
  const std::string what = source + " = '" + options.profiles_file + "': ";
  std::error_code ec;
  if (std::filesystem::is_directory(options.profiles_file, ec)) {
    throw std::invalid_argument(what + "is a directory, not a Fast DDS XML profiles file");
  }
  if (!std::ifstream(options.profiles_file).good()) {
    throw std::invalid_argument(what + "not a readable Fast DDS XML profiles file");
  }
  // Loaded here, so that a file that is not XML, or lacks the participant profile, is a bad
  // argument (exit 2) of every service rather than a DDS failure later. Fast DDS keeps the
  // profiles: DdsNode's own load of the same file is then a no-op.
  auto* factory = dds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(options.profiles_file) != ReturnCode_t::RETCODE_OK) {
    throw std::invalid_argument(what +
                                "not a valid Fast DDS XML profiles file (the parser's message "
                                "is above)");
  }
  dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::invalid_argument(what + "has no participant profile '" + kParticipantProfile +
                                "' (see deploy/dds/quad_qos.xml)");
  }
  options.keystore = resolveKeystore(keystore_flag, insecure_flag);
  if (options.secure()) checkKeystore(keystoreFiles(options.keystore, role));
  return options;
}

std::string contractOfUserData(const std::vector<eprosima::fastrtps::rtps::octet>& user_data) {
  const std::string text(user_data.begin(), user_data.end());
  const std::string prefix = kContractUserDataPrefix;
  const std::size_t at = text.find(prefix);
  if (at == std::string::npos) return {};
  std::string hash;
  for (std::size_t i = at + prefix.size(); i < text.size() && hash.size() < 64; ++i) {
    const char c = text[i];
    if (!std::isxdigit(static_cast<unsigned char>(c))) break;
    hash += c;
  }
  return hash;
}

std::shared_ptr<MalformedSampleCounter> DdsInputCounters::topicCounter(const std::string& topic) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& c : topics_) {
    if (c->topic() == topic) return c;
  }
  topics_.push_back(std::make_shared<MalformedSampleCounter>(topic));
  return topics_.back();
}

uint64_t DdsInputCounters::malformedSamples() const {
  std::lock_guard<std::mutex> lock(mutex_);
  uint64_t sum = 0;
  for (const auto& c : topics_) sum += c->count();
  return sum;
}

WriterId writerIdOf(const eprosima::fastrtps::rtps::GUID_t& guid) {
  WriterId id{};
  std::copy(guid.guidPrefix.value, guid.guidPrefix.value + 12, id.begin());
  std::copy(guid.entityId.value, guid.entityId.value + 4, id.begin() + 12);
  return id;
}

WriterId writerIdOf(const eprosima::fastrtps::rtps::InstanceHandle_t& handle) {
  WriterId id{};
  for (std::size_t i = 0; i < id.size(); ++i) id[i] = handle.value[static_cast<uint8_t>(i)];
  return id;
}

void logConflicts(const std::vector<StrengthConflict>& conflicts) {
  for (const StrengthConflict& c : conflicts) {
    spdlog::warn(
        "ownership conflict: controllers '{}' and '{}' of vehicle {} both offer ownership "
        "strength {}; Fast DDS gives the vehicle to the writer with the lower GUID, the other's "
        "commands are not applied while it lives (give each controller its own "
        "controller.ownership_strength / --ownership-strength)",
        c.first, c.second, c.vehicle_id, c.strength);
  }
}

// Compares every discovered participant's contract (USER_DATA) with this process's, keeps the
// control writers' registry, and counts the refusals of DDS-Security and (secure nodes) the
// participants that left before they authenticated. Runs on Fast DDS's discovery, receive and
// event threads; logs each kind at most once a second.
class DdsNode::ContractListener final : public dds::DomainParticipantListener {
 public:
  ContractListener(std::string ours, bool secure, const ParticipantAdmission& admission,
                   std::shared_ptr<DdsInputCounters> counters,
                   std::shared_ptr<ControlWriterRegistry> control_writers)
      : ours_(std::move(ours)),
        secure_(secure),
        admission_(admission),
        limit_(admission),
        counters_(std::move(counters)),
        control_writers_(std::move(control_writers)) {}

  void on_publisher_discovery(dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::WriterDiscoveryInfo;
    if (info.info.topicName().to_string() != kControlCommandTopic.name) return;
    const WriterId id = writerIdOf(info.info.guid());
    if (info.status == Info::REMOVED_WRITER) {
      control_writers_->remove(id);
      return;
    }
    ControlWriterInfo w;
    w.id = id;
    w.strength = info.info.m_qos.m_ownershipStrength.value;
    const auto& data = info.info.m_qos.m_userData.data_vec();
    if (auto identity = parseControlWriterUserData(std::string(data.begin(), data.end()))) {
      w.name = identity->name;
      w.has_vehicle = true;
      w.vehicle_id = identity->vehicle_id;
    } else {
      w.name = writerIdText(id);
    }
    logConflicts(control_writers_->add(w));
  }

  void on_participant_discovery(
      dds::DomainParticipant* participant,
      eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    if (secure_ && (info.status == Info::REMOVED_PARTICIPANT ||
                    info.status == Info::DROPPED_PARTICIPANT)) {
      if (pending_.left(writerIdOf(info.info.m_guid))) {
        counters_->countLeftUnauthenticated();
        uint64_t suppressed = 0;
        if (left_warning_.allow(steadyNowNs(), &suppressed)) {
          std::ostringstream guid;
          guid << info.info.m_guid;
          spdlog::warn(
              "participant {} ('{}') {} before it authenticated: its DDS-Security handshake "
              "with this service never completed ({} more not logged)",
              guid.str(), info.info.m_participantName.to_string(),
              info.status == Info::REMOVED_PARTICIPANT ? "left" : "was dropped (lease expired)",
              suppressed);
        }
      }
      return;
    }
    // At discovery only: a participant's announcements are not authenticated, so a changed
    // USER_DATA of a known participant could come from anyone; an ignored participant is
    // checked again at its first announcement after the hold (Fast DDS patch 0014).
    if (info.status != Info::DISCOVERED_PARTICIPANT) return;
    counters_->countDiscovered();
    const std::string theirs = contractOfUserData(info.info.m_userData.data_vec());
    if (theirs.empty()) {
      // Another vendor's tool, or a build without the mechanism: accepted (architecture.md,
      // IDL contract); a sample that does not fit this build's types is refused.
      counters_->countWithoutContract();
      uint64_t suppressed = 0;
      if (no_contract_info_.allow(steadyNowNs(), &suppressed)) {
        spdlog::info(
            "participant {} announces no IDL contract (no quad-idl USER_DATA: another vendor's "
            "tool?): accepted, its samples are decoded only if they fit this build's types ({} "
            "more not logged)",
            info.info.m_participantName.to_string(), suppressed);
      }
    } else if (theirs != ours_) {
      // Another build's contract: ignored, so none of its endpoints is ever matched (Fast DDS
      // patch 0009; from on_participant_discovery it takes effect before any handshake).
      counters_->countContractMismatch();
      const ReturnCode_t ignored = participant->ignore_participant(info.info.m_key);
      uint64_t suppressed = 0;
      if (warning_.allow(steadyNowNs(), &suppressed)) {
        if (ignored == ReturnCode_t::RETCODE_OK) {
          spdlog::warn(
              "participant {} uses IDL contract {}, this process {}: ignored, none of its "
              "endpoints is matched ({} more mismatched participants not logged)",
              info.info.m_participantName.to_string(), theirs, ours_, suppressed);
        } else {
          spdlog::error(
              "participant {} uses IDL contract {}, this process {}, and could not be ignored "
              "(Fast DDS return code {}: table of ignored participants full?): its endpoints "
              "may match; only samples that fit this build's types are decoded ({} more "
              "mismatched participants not logged)",
              info.info.m_participantName.to_string(), theirs, ours_, ignored(), suppressed);
        }
      }
      return;  // not pending: an ignored participant is removed without a handshake
    }
    AdmissionLimit::Prefix prefix;
    std::copy(std::begin(info.info.m_guid.guidPrefix.value),
              std::end(info.info.m_guid.guidPrefix.value), prefix.begin());
    const int64_t now_ns = steadyNowNs();
    if (limit_.discovered(prefix, now_ns) == AdmissionLimit::Decision::kRefused) {
      // Beyond the admission limit: ignored for the hold, so that a flood of newcomers costs
      // this service a discovery each, not a handshake and endpoint matching each.
      counters_->countRateLimited();
      const ReturnCode_t ignored = participant->ignore_participant(info.info.m_key);
      uint64_t suppressed = 0;
      const bool log = rate_warning_.allow(now_ns, &suppressed);
      if (ignored == ReturnCode_t::RETCODE_OK) {
        if (log) {
          spdlog::warn(
              "participant {} discovered beyond the admission limit of {} new participants a "
              "second (burst {}): ignored for {} s, then heard again at its next announcement "
              "and admitted then if the limit allows (discovery section; {} more not logged)",
              info.info.m_participantName.to_string(), admission_.new_participants_per_s,
              admission_.new_participant_burst, admission_.rate_limited_hold_s, suppressed);
        }
        return;  // not pending: removed without a handshake
      }
      if (log) {
        spdlog::error(
            "participant {} discovered beyond the admission limit could not be ignored (Fast DDS "
            "return code {}: table of ignored participants full?): admitted ({} more not logged)",
            info.info.m_participantName.to_string(), ignored(), suppressed);
      }
    }
    if (secure_) pending_.discovered(writerIdOf(info.info.m_guid));
  }

  void onParticipantAuthentication(
      dds::DomainParticipant*,
      eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    using Info = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo;
    pending_.ended(writerIdOf(info.guid));
    if (info.status != Info::UNAUTHORIZED_PARTICIPANT) return;
    counters_->countUnauthorized();
    uint64_t suppressed = 0;
    if (auth_warning_.allow(steadyNowNs(), &suppressed)) {
      std::ostringstream guid;
      guid << info.guid;
      spdlog::warn(
          "participant {} failed DDS-Security authentication (no valid identity of this "
          "keystore's CA, permissions refused, or no answer to this participant's handshake "
          "because it refused this identity): not matched ({} more not logged)",
          guid.str(), suppressed);
    }
  }

 private:
  const std::string ours_;
  const bool secure_;
  const ParticipantAdmission admission_;
  AdmissionLimit limit_;  // bounded (AdmissionLimit::kDefaultCapacity refused participants)
  const std::shared_ptr<DdsInputCounters> counters_;
  const std::shared_ptr<ControlWriterRegistry> control_writers_;
  PendingAuthentications pending_;  // bounded (kDefaultCapacity participants)
  RateLimiter warning_;
  RateLimiter no_contract_info_;
  RateLimiter auth_warning_;
  RateLimiter left_warning_;
  RateLimiter rate_warning_;
};

DdsNode::DdsNode(const DdsOptions& options, const std::string& name, VehicleScope scope,
                 std::string_view contract)
    : options_(options),
      scope_(scope),
      counters_(std::make_shared<DdsInputCounters>()),
      control_writers_(std::make_shared<ControlWriterRegistry>()),
      contract_listener_(std::make_unique<ContractListener>(std::string(contract), options.secure(),
                                                            options.admission, counters_,
                                                            control_writers_)) {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(options.profiles_file) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot load DDS profiles from '" + options.profiles_file +
                   "' (not a valid Fast DDS XML profiles file)");
  }
  dds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError(std::string("participant profile '") + kParticipantProfile + "' missing in '" +
                   options.profiles_file + "'");
  }
  qos.name(name);
  const std::string user_data = std::string(kContractUserDataPrefix) + std::string(contract);
  qos.user_data().setValue(
      std::vector<eprosima::fastrtps::rtps::octet>(user_data.begin(), user_data.end()));
  // How long an ignored participant stays ignored (Fast DDS patch 0014; without it, for good).
  qos.properties().properties().emplace_back(kIgnoredParticipantHoldProperty,
                                             std::to_string(options.admission.rate_limited_hold_s));
  if (options.secure()) {
    addSecurityProperties(keystoreFiles(options.keystore, options.role), &qos.properties());
  }
  discovery_settings_ = describeDiscovery(qos.wire_protocol(), options.domain_id);
  // Mask none: the listener gets the discovery callbacks (never masked) and no entity status.
  participant_ = factory->create_participant(static_cast<dds::DomainId_t>(options.domain_id), qos,
                                             contract_listener_.get(), dds::StatusMask::none());
  if (participant_ == nullptr) {
    dds::Log::Flush();  // Fast DDS's reason first
    throw DdsError("cannot create the DDS participant on domain " +
                   std::to_string(options.domain_id) +
                   (options.secure() ? std::string(" with DDS-Security (keystore '") +
                                           options.keystore + "', role " +
                                           roleName(options.role) + "; Fast DDS's message is above)"
                                     : std::string(" (without DDS-Security)")));
  }
  // Before any writer exists: a writer filters for a filtered reader only if its own
  // participant knows the filter class.
  if (participant_->register_content_filter_factory(
          kEveryNthFilterClass, everyNthFilterFactory()) != ReturnCode_t::RETCODE_OK) {
    shutdown();
    throw DdsError(std::string("cannot register the content filter ") + kEveryNthFilterClass);
  }
  // Per-vehicle scoping: a writer and a reader match only if their partitions do, so a plant and
  // a controller never receive another vehicle's samples (docs/security.md, Partitions).
  dds::PublisherQos pub_qos = dds::PUBLISHER_QOS_DEFAULT;
  pub_qos.partition().push_back(scope_.partition().c_str());
  dds::SubscriberQos sub_qos = dds::SUBSCRIBER_QOS_DEFAULT;
  sub_qos.partition().push_back(scope_.partition().c_str());
  publisher_ = participant_->create_publisher(pub_qos);
  subscriber_ = participant_->create_subscriber(sub_qos);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    shutdown();
    throw DdsError("cannot create the DDS publisher/subscriber");
  }
  try {
    company_watch_ = std::thread([this] { watchForCompany(); });
  } catch (const std::system_error& e) {
    shutdown();  // the participant must not outlive its listener
    throw DdsError(std::string("cannot start the discovery watch thread: ") + e.what());
  }
}

void DdsNode::watchForCompany() {
  std::unique_lock<std::mutex> lock(company_mutex_);
  const bool stopped = company_cv_.wait_for(
      lock, std::chrono::duration<double>(kAloneWarningAfterS), [this] { return company_stop_; });
  if (stopped || participantsDiscovered() > 0) return;
  spdlog::warn(
      "no other DDS participant discovered in {:.0f} s on domain {} ({}): if the other services "
      "run, this host's discovery traffic does not reach them or theirs does not reach it "
      "(multicast blocked on the network? then give the profiles file's quad_participant the "
      "peers in initialPeersList and this host in metatrafficUnicastLocatorList: "
      "docs/services.md, Discovery)",
      kAloneWarningAfterS, options_.domain_id, discovery_settings_);
}

std::string DdsNode::aloneHint() const {
  if (participantsDiscovered() > 0) return {};
  return "; no other DDS participant discovered at all (" + discovery_settings_ +
         "): discovery traffic may be blocked between the hosts";
}

std::string describeDiscovery(const dds::WireProtocolConfigQos& wire, int domain_id) {
  using eprosima::fastrtps::rtps::DiscoveryProtocol_t;
  const auto& builtin = wire.builtin;
  const auto list = [](const eprosima::fastrtps::rtps::LocatorList_t& locators) {
    std::ostringstream out;
    bool first = true;
    for (const auto& l : locators) {
      out << (first ? "" : ", ") << l;
      first = false;
    }
    return out.str();
  };
  std::string out;
  switch (builtin.discovery_config.discoveryProtocol) {
    case DiscoveryProtocol_t::SIMPLE: out = "simple discovery"; break;
    case DiscoveryProtocol_t::CLIENT:
    case DiscoveryProtocol_t::SUPER_CLIENT: {
      std::string servers;
      for (const auto& server : builtin.discovery_config.m_DiscoveryServers) {
        servers += (servers.empty() ? "" : ", ") + list(server.metatrafficUnicastLocatorList);
      }
      out = "discovery server client of [" + servers + "]";
      break;
    }
    default:
      out = "discovery protocol " +
            std::to_string(static_cast<int>(builtin.discovery_config.discoveryProtocol));
      break;
  }
  const bool multicast_default = builtin.metatrafficMulticastLocatorList.empty() &&
                                 builtin.metatrafficUnicastLocatorList.empty();
  if (multicast_default) {
    out += ", multicast 239.255.0.1:" +
           std::to_string(wire.port.getMulticastPort(static_cast<uint32_t>(domain_id))) +
           " (Fast DDS default)";
  } else if (builtin.metatrafficMulticastLocatorList.empty()) {
    out += ", multicast off, metatraffic unicast [" + list(builtin.metatrafficUnicastLocatorList) +
           "]";
  } else {
    out += ", multicast [" + list(builtin.metatrafficMulticastLocatorList) + "]";
  }
  if (!builtin.initialPeersList.empty()) {
    out += ", initial peers [" + list(builtin.initialPeersList) + "]";
  } else {
    // Without initial peers Fast DDS announces to the metatraffic multicast group, if any.
    if (multicast_default) {
      out += ", initial peers: the multicast group (Fast DDS default)";
    } else if (!builtin.metatrafficMulticastLocatorList.empty()) {
      out += ", initial peers: the multicast group";
    } else {
      out += ", no initial peers";
    }
  }
  return out;
}

DdsNode::~DdsNode() {
  shutdown();
}

void DdsNode::shutdown() {
  if (company_watch_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(company_mutex_);
      company_stop_ = true;
    }
    company_cv_.notify_all();
    company_watch_.join();
  }
  if (participant_ == nullptr) return;
  // Detach listeners first so that no callback runs into a half-destroyed service.
  if (subscriber_ != nullptr) {
    std::vector<dds::DataReader*> readers;
    subscriber_->get_datareaders(readers);
    for (auto* r : readers) r->set_listener(nullptr);
  }
  if (publisher_ != nullptr) {
    std::vector<dds::DataWriter*> writers;
    publisher_->get_datawriters(writers);
    for (auto* w : writers) w->set_listener(nullptr);
  }
  participant_->delete_contained_entities();
  participant_->set_listener(nullptr);
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
  publisher_ = nullptr;
  subscriber_ = nullptr;
  topics_.clear();
}

std::string DdsNode::refusalHint() const {
  if (!options_.secure()) return "inconsistent QoS?";
  return std::string("not allowed by the DDS-Security permissions of role ") +
         roleName(options_.role) + " (" + keystoreFiles(options_.keystore, options_.role).permissions +
         "), or inconsistent QoS; Fast DDS's message is above";
}

dds::Topic* DdsNode::topic(const TopicSpec& spec) {
  auto it = topics_.find(spec.name);
  if (it != topics_.end()) return it->second;
  dds::TypeSupport type(spec.make_type(spec, counters_->topicCounter(spec.name)));
  const std::string type_name = type.get_type_name();
  if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot register DDS type " + type_name);
  }
  dds::Topic* t = participant_->create_topic(spec.name, type_name, dds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw DdsError(std::string("cannot create DDS topic ") + spec.name);
  topics_[spec.name] = t;
  return t;
}

dds::DataWriter* DdsNode::createWriter(const TopicSpec& spec, Deadline deadline,
                                       dds::DataWriterListener* listener,
                                       const dds::StatusMask& mask) {
  dds::Topic* t = topic(spec);
  const std::string profile = spec.writer_profile;
  dds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("data_writer profile '" + profile + "' missing in '" + options_.profiles_file +
                   "'");
  }
  if (hasDeadline(deadline)) qos.deadline().period = toDuration(deadline.period_s);
  dds::DataWriter* w = publisher_->create_datawriter(t, qos, listener, mask);
  if (w == nullptr) {
    dds::Log::Flush();
    throw DdsError("cannot create the writer of " + t->get_name() + " with profile '" + profile +
                   "' (" + refusalHint() + ")");
  }
  return w;
}

dds::DataWriter* DdsNode::createControlWriter(const ControlWriterOffer& offer, Deadline deadline,
                                              dds::DataWriterListener* listener,
                                              const dds::StatusMask& mask) {
  dds::Topic* t = topic(kControlCommandTopic);
  const std::string profile = kControlCommandTopic.writer_profile;
  dds::DataWriterQos qos;
  if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("data_writer profile '" + profile + "' missing in '" + options_.profiles_file +
                   "'");
  }
  if (hasDeadline(deadline)) qos.deadline().period = toDuration(deadline.period_s);
  qos.ownership_strength().value = offer.strength;
  const std::string user_data = controlWriterUserData(offer.name, offer.vehicle_id);
  qos.user_data().setValue(
      std::vector<eprosima::fastrtps::rtps::octet>(user_data.begin(), user_data.end()));
  dds::DataWriter* w = publisher_->create_datawriter(t, qos, listener, mask);
  if (w == nullptr) {
    throw DdsError("cannot create the writer of " + t->get_name() + " with profile '" + profile +
                   "' (inconsistent QoS?)");
  }
  ControlWriterInfo own;
  own.id = writerIdOf(w->guid());
  own.name = offer.name.substr(0, kMaxControllerNameLength);
  own.has_vehicle = true;
  own.vehicle_id = offer.vehicle_id;
  own.strength = offer.strength;
  own.local = true;
  logConflicts(control_writers_->add(own));
  return w;
}

dds::TopicDescription* DdsNode::everyNthCycle(dds::Topic* topic, uint64_t n) {
  if (n < 1 || n > kMaxEveryNth) {
    throw DdsError("every-n-th-cycle filter on " + topic->get_name() + ": n = " +
                   std::to_string(n) + " must be in [1, " + std::to_string(kMaxEveryNth) + "]");
  }
  if (n == 1) return topic;
  const std::string name = topic->get_name() + "/every_" + std::to_string(n);
  if (auto* existing = participant_->lookup_topicdescription(name)) return existing;
  dds::ContentFilteredTopic* cft = participant_->create_contentfilteredtopic(
      name, topic, std::to_string(n), {}, kEveryNthFilterClass);
  if (cft == nullptr) {
    throw DdsError("cannot create the filtered topic " + name + " (filter " + kEveryNthFilterClass +
                   " accepts vehicle_state and control_command only)");
  }
  return cft;
}

dds::DataReader* DdsNode::createReader(const TopicSpec& spec, Deadline deadline,
                                       dds::DataReaderListener* listener,
                                       const dds::StatusMask& mask, uint64_t every_nth) {
  dds::TopicDescription* t = everyNthCycle(topic(spec), every_nth);
  const std::string profile = spec.reader_profile;
  dds::DataReaderQos qos;
  if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("data_reader profile '" + profile + "' missing in '" + options_.profiles_file +
                   "'");
  }
  if (hasDeadline(deadline)) qos.deadline().period = toDuration(deadline.period_s);
  dds::DataReader* r = subscriber_->create_datareader(t, qos, listener, mask);
  if (r == nullptr) {
    dds::Log::Flush();
    throw DdsError("cannot create the reader of " + t->get_name() + " with profile '" + profile +
                   "' (" + refusalHint() + ")");
  }
  return r;
}

bool waitForReaders(dds::DataWriter* writer, int count, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    dds::PublicationMatchedStatus status;
    writer->get_publication_matched_status(status);
    if (status.current_count >= count) return true;
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

bool waitForWriters(dds::DataReader* reader, int count, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    dds::SubscriptionMatchedStatus status;
    reader->get_subscription_matched_status(status);
    if (status.current_count >= count) return true;
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

eprosima::fastrtps::Duration_t toDuration(double seconds) {
  const double whole = std::floor(seconds);
  const auto nanos = static_cast<uint32_t>(std::llround((seconds - whole) * 1e9));
  return eprosima::fastrtps::Duration_t(static_cast<int32_t>(whole), nanos);
}

ParticipantAdmission admissionOf(const config::DiscoveryConfig& discovery) {
  ParticipantAdmission a;
  a.new_participants_per_s = discovery.new_participants_per_s;
  a.new_participant_burst = discovery.new_participant_burst;
  a.rate_limited_hold_s = discovery.rate_limited_hold_s;
  return a;
}

DdsOptions ddsOptions(const Startup& startup, DdsRole role) {
  // Fast DDS logs to stdout by default; Info and above go to stderr with the service's own logs
  // (first: loading the profiles below may log the XML parser's errors), at most 5 a second of
  // each category and kind: some are logged per message a remote participant sends.
  auto consumer = std::make_unique<dds::StdoutErrConsumer>();
  consumer->stderr_threshold(dds::Log::Kind::Info);
  dds::Log::ClearConsumers();
  dds::Log::RegisterConsumer(std::make_unique<RateLimitedLogConsumer>(std::move(consumer)));
  try {
    return resolveDdsOptions(role, startup.domainFlag(), startup.profilesFlag(),
                             startup.keystoreFlag(), startup.insecureFlag());
  } catch (const std::invalid_argument& e) {
    dds::Log::Flush();  // the parser's messages before ours
    throw UsageError(e.what());
  } catch (const KeystoreError& e) {
    throw UsageError(std::string("DDS-Security (role ") + roleName(role) + "): " + e.what());
  }
}

DdsOptions ddsOptions(const Startup& startup, DdsRole role, const config::SystemConfig& config) {
  DdsOptions options = ddsOptions(startup, role);
  options.admission = admissionOf(config.discovery);
  return options;
}

int64_t toNanoseconds(const eprosima::fastrtps::rtps::Time_t& t) {
  return static_cast<int64_t>(t.seconds()) * 1000000000LL + static_cast<int64_t>(t.nanosec());
}

eprosima::fastrtps::Time_t toDdsTime(int64_t ns) {
  return eprosima::fastrtps::Time_t(static_cast<int32_t>(ns / 1000000000LL),
                                    static_cast<uint32_t>(ns % 1000000000LL));
}

}  // namespace quad::services
