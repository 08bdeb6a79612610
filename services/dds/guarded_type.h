#pragma once

// The topic types as DdsNode registers them: the fastddsgen-generated PubSubType of each IDL
// type, guarded so that no byte sequence a remote writer sends can throw out of the middleware.
//
// Why: fastddsgen 2.3's generated deserialize() catches only NotEnoughMemoryException; any other
// fastcdr exception (BadParamException for an unknown CDR encapsulation, e.g. a first payload
// byte pair 0x00 0xFF) escapes into a Fast DDS thread and terminates the process.
//
// What Fast DDS 2.9 does with a sample whose deserialize() returns false (ReadTakeCommand,
// src/cpp/fastdds/subscriber/DataReaderImpl/ReadTakeCommand.hpp of v2.9.1): the change is
// removed from the reader's history and the read/take goes on with the next one, so
// take_next_sample() returns the next valid sample, or RETCODE_NO_DATA when there is none (never
// an error code). A `while (take_next_sample(...) == RETCODE_OK)` loop therefore takes every
// valid sample after a malformed one; the data object handed to take may be partly overwritten
// by a failed sample, but it is not returned as a sample.
//
// Each dropped sample is counted (MalformedSampleCounter, shared with the owner so that the count
// outlives the participant) and logged, at most once a second per topic, naming the topic and the
// reason. A payload longer than the type's maximum serialized size is malformed too (the
// generated code would decode its prefix and ignore the rest).
//
// Counting: exactly one count per malformed sample. A reader of a keyed topic whose writer sends no
// key hash inline (Fast DDS 2.9 writers send it only to readers that ask for inline QoS) decodes
// each sample twice: once on reception to compute its key (DataReaderHistory, which then calls
// getKey() on the decoded object and keeps the sample even if decoding failed) and once on take.
// The counter recognises the reception decode by the getKey() that follows it on the same thread
// and remembers the payload, so that the failure of the same payload on take is not counted again
// (at most kMaxRemembered payloads are remembered; beyond that a sample may count twice). The
// every-N-th-cycle content filter uses tryDeserialize(), which neither counts nor logs.

#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>

#include <atomic>
#include <cstdint>
#include <exception>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "services/runtime/rate_limit.h"

namespace quad::services {

/// The malformed samples of one topic in one process: a count and a rate-limited warning.
/// Thread-safe (called from any middleware thread).
class MalformedSampleCounter {
 public:
  /// Payloads remembered between a failed reception decode and its take.
  static constexpr std::size_t kMaxRemembered = 1024;

  explicit MalformedSampleCounter(std::string topic) : topic_(std::move(topic)) {}

  /// Counts one dropped sample and logs a warning naming the topic and `reason`, at most once a
  /// second (the ones not logged are counted in the next line).
  void record(const std::string& reason);

  /// The bookkeeping of GuardedPubSubType (see the header comment): `type` is the calling type
  /// object, `payload` and `data` the arguments of its deserialize() / getKey().
  void decodeFailed(const void* type, const void* payload, const void* data,
                    const std::string& reason);
  void decodeSucceeded(const void* type, const void* payload, const void* data);
  void keyComputed(const void* type, const void* data);

  uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  const std::string& topic() const { return topic_; }

 private:
  bool forget(const void* payload);  // true if it was remembered

  const std::string topic_;
  std::atomic<uint64_t> count_{0};
  RateLimiter warning_;
  std::mutex mutex_;
  std::vector<const void*> remembered_;  // payloads counted on reception, oldest first
  std::atomic<std::size_t> remembered_size_{0};
};

/// The non-template face of every guarded type (reachable by dynamic_cast from the registered
/// TopicDataType).
class GuardedType {
 public:
  virtual ~GuardedType() = default;

  /// Deserializes `payload` into `data` (an object of the topic's type) without counting or
  /// logging. Returns false, with the reason in *reason (if not null), for a payload that is not a
  /// valid sample of the type; never throws. On false, *data is unspecified (partly written).
  virtual bool tryDeserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data,
                              std::string* reason) = 0;

  /// The counter of the samples deserialize() dropped.
  virtual const std::shared_ptr<MalformedSampleCounter>& counter() const = 0;
};

/// `Generated` is a fastddsgen PubSubType (e.g. msg::VehicleStatePubSubType). Usable on its own
/// (fuzz targets, unit tests): GuardedPubSubType<msg::VehicleStatePubSubType>
/// t("quad/vehicle_state"); msg::VehicleState s; bool ok = t.deserialize(&payload, &s);
template <class Generated>
class GuardedPubSubType final : public Generated, public GuardedType {
 public:
  using type = typename Generated::type;

  /// `topic` names the topic in the log lines; `type_name` (empty: the generated IDL name) is the
  /// name registered with DDS; `counter` (null: a new one) receives the malformed samples.
  explicit GuardedPubSubType(std::string topic, std::string type_name = {},
                             std::shared_ptr<MalformedSampleCounter> counter = nullptr)
      : counter_(counter ? std::move(counter)
                         : std::make_shared<MalformedSampleCounter>(std::move(topic))) {
    if (!type_name.empty()) this->setName(type_name.c_str());
  }

  /// Never throws: false (sample dropped, counted, logged) for any payload that is not a valid
  /// sample of the type.
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    std::string reason;
    if (tryDeserialize(payload, data, &reason)) {
      counter_->decodeSucceeded(this, payload, data);
      return true;
    }
    counter_->decodeFailed(this, payload, data, reason);
    return false;
  }

  bool tryDeserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data,
                      std::string* reason) override {
    const char* why = nullptr;
    std::string what;
    try {
      if (payload == nullptr || data == nullptr) {
        why = "no payload";
      } else if (payload->length > this->m_typeSize) {
        what = "payload of " + std::to_string(payload->length) +
               " bytes is longer than the type's maximum of " + std::to_string(this->m_typeSize);
      } else if (payload->length < 4 || payload->data == nullptr) {
        what = "payload of " + std::to_string(payload->length) +
               " bytes is shorter than the 4-byte CDR encapsulation header";
      } else if (!Generated::deserialize(payload, data)) {
        why = "truncated: the payload ends inside the sample";
      } else {
        return true;
      }
    } catch (const std::exception& e) {
      what = e.what();
      if (what.empty()) what = "CDR decoding error";
    } catch (...) {
      why = "CDR decoding error (unknown exception)";
    }
    if (reason != nullptr) *reason = why != nullptr ? std::string(why) : what;
    return false;
  }

  /// The key of a decoded sample (of the partly decoded one after a failed reception decode:
  /// Fast DDS keeps the sample in the instance of that key until the take drops it). Never
  /// throws; true for any object of the type (a false would leave the sample in the reader's
  /// history for good).
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5 = false) override {
    counter_->keyComputed(this, data);
    try {
      if (Generated::getKey(data, handle, force_md5)) return true;
    } catch (...) {
    }
    *handle = eprosima::fastrtps::rtps::InstanceHandle_t();
    handle->value[15] = 1;  // a defined handle: one instance for the keys that failed
    return true;
  }

  const std::shared_ptr<MalformedSampleCounter>& counter() const override { return counter_; }

 private:
  std::shared_ptr<MalformedSampleCounter> counter_;
};

}  // namespace quad::services
