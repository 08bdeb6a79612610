#include "services/dds/every_nth_filter.h"

#include <cctype>
#include <cstring>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include "idl/control_commandPubSubTypes.h"
#include "idl/vehicle_statePubSubTypes.h"
#include "services/dds/guarded_type.h"
#include "services/dds/topics.h"

namespace quad::services {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

std::optional<uint64_t> parseEveryNth(const char* expression) {
  if (expression == nullptr) return std::nullopt;
  const char* p = expression;
  while (std::isspace(static_cast<unsigned char>(*p))) ++p;
  if (!std::isdigit(static_cast<unsigned char>(*p))) return std::nullopt;
  uint64_t n = 0;
  while (std::isdigit(static_cast<unsigned char>(*p))) {
    n = n * 10 + static_cast<uint64_t>(*p - '0');
    if (n > kMaxEveryNth) return std::nullopt;
    ++p;
  }
  while (std::isspace(static_cast<unsigned char>(*p))) ++p;
  if (*p != '\0' || n < 1) return std::nullopt;
  return n;
}

namespace {

// The cycle a sample belongs to.
uint64_t cycleOf(const msg::VehicleState& s) {
  return s.seq();
}
uint64_t cycleOf(const msg::ControlCommand& c) {
  return c.state_seq();
}

// IContentFilter has no virtual destructor: every instance this factory makes derives from this
// base, through which delete_content_filter deletes it.
class FilterBase : public dds::IContentFilter {
 public:
  virtual ~FilterBase() = default;
};

// One filter per (writer, filtered reader) on the writer's side and per filtered reader on the
// reader's side. evaluate() runs inside the writer's write() (the control path, for the control
// topic): it deserializes into a local sample (fixed-size types: no allocation) and shares
// nothing, so it takes no lock whichever middleware thread calls it.
template <class T>
class EveryNthFilter final : public FilterBase {
 public:
  EveryNthFilter(const dds::TopicDataType* type, uint64_t n)
      : type_(type),
        guarded_(dynamic_cast<GuardedType*>(const_cast<dds::TopicDataType*>(type))),
        n_(n) {}

  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&,
                const GUID_t&) const override {
    if (n_ <= 1) return true;
    T sample;
    // deserialize() only reads the payload; the interface just is not const-correct.
    auto* p = const_cast<SerializedPayload*>(&payload);
    // A guarded type (every type DdsNode registers) decodes without counting: a malformed
    // sample passes and is counted once, when the reader drops it on take.
    const bool decoded = guarded_ != nullptr
                             ? guarded_->tryDeserialize(p, &sample, nullptr)
                             : const_cast<dds::TopicDataType*>(type_)->deserialize(p, &sample);
    if (!decoded) {
      return true;  // not ours to judge: the reader's own checks will see it
    }
    return everyNthPasses(cycleOf(sample), n_);
  }

 private:
  const dds::TopicDataType* type_;
  GuardedType* const guarded_;  // null for a type that is not guarded
  const uint64_t n_;
};

class EveryNthFactory final : public dds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char* filter_class_name, const char* type_name,
                                     const dds::TopicDataType* data_type,
                                     const char* filter_expression,
                                     const ParameterSeq& filter_parameters,
                                     dds::IContentFilter*& filter_instance) override {
    if (filter_class_name == nullptr || std::strcmp(filter_class_name, kEveryNthFilterClass) != 0 ||
        type_name == nullptr || data_type == nullptr) {
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    if (filter_expression == nullptr) {
      // An update of the parameters only: this filter has none, the instance stays.
      return filter_instance != nullptr ? ReturnCode_t::RETCODE_OK
                                        : ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    const std::optional<uint64_t> n = parseEveryNth(filter_expression);
    if (!n || filter_parameters.length() != 0) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    FilterBase* made = nullptr;
    const std::string_view idl_type = type_name;
    if (idl_type == msg::VehicleStatePubSubType().getName()) {
      made = new EveryNthFilter<msg::VehicleState>(data_type, *n);
    } else if (idl_type == msg::ControlCommandPubSubType().getName()) {
      made = new EveryNthFilter<msg::ControlCommand>(data_type, *n);
    } else {
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    delete static_cast<FilterBase*>(filter_instance);  // replaced (the expression changed)
    filter_instance = made;
    return ReturnCode_t::RETCODE_OK;
  }

  ReturnCode_t delete_content_filter(const char* filter_class_name,
                                     dds::IContentFilter* filter_instance) override {
    if (filter_class_name == nullptr || std::strcmp(filter_class_name, kEveryNthFilterClass) != 0) {
      return ReturnCode_t::RETCODE_BAD_PARAMETER;
    }
    delete static_cast<FilterBase*>(filter_instance);
    return ReturnCode_t::RETCODE_OK;
  }
};

}  // namespace

dds::IContentFilterFactory* everyNthFilterFactory() {
  static EveryNthFactory factory;
  return &factory;
}

}  // namespace quad::services
