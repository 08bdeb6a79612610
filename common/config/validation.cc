#include "common/config/validation.h"

#include <fcntl.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>
#include <system_error>

#include "common/config/config_error.h"

namespace quad::config::detail {
namespace {

/// Collects syntax errors as "<source>:<line>:<col>: <message>" (one-based line and column).
class CollectingErrorCollector : public google::protobuf::io::ErrorCollector {
 public:
  explicit CollectingErrorCollector(const std::string& source) : source_(source) {}

  void AddError(int line, google::protobuf::io::ColumnNumber column,
                const std::string& message) override {
    std::string where = source_;
    if (line >= 0) {
      where += ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1);
    }
    errors_.push_back(where + ": " + message);
  }

  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::string source_;
  std::vector<std::string> errors_;
};

/// A range bound as written in the .proto comments: integers in full ("100000", not the
/// shorter "1e+05" of formatDouble).
std::string formatBound(double b) {
  if (std::abs(b) < 1e15 && std::floor(b) == b) {
    return std::to_string(static_cast<long long>(b));
  }
  return formatDouble(b);
}

}  // namespace

std::string formatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  if (res.ec != std::errc()) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  }
  return std::string(buf.data(), res.ptr);
}

std::string indexed(const std::string& path, int i) {
  return path + "[" + std::to_string(i) + "]";
}

// ---------------------------------------------------------------------------------------------
// Validator

void Validator::fail(const std::string& message) {
  errors_.push_back(prefixed_ ? source_ + ": " + message : message);
}

bool Validator::require(const std::string& path, double v, bool ok, const std::string& range) {
  if (!ok) fail(path + " = " + formatDouble(v) + ": must be " + range);
  return ok;
}

bool Validator::positive(const std::string& path, double v) {
  return require(path, v, std::isfinite(v) && v > 0.0, "> 0 and finite");
}

bool Validator::nonNegative(const std::string& path, double v) {
  return require(path, v, std::isfinite(v) && v >= 0.0, ">= 0 and finite");
}

bool Validator::finite(const std::string& path, double v) {
  return require(path, v, std::isfinite(v), "finite");
}

// NaN fails both comparisons; the bounds are finite, so an infinite v fails one of them.
bool Validator::openClosed(const std::string& path, double v, double lo, double hi) {
  return require(path, v, v > lo && v <= hi,
                 "in (" + formatBound(lo) + ", " + formatBound(hi) + "]");
}

bool Validator::closed(const std::string& path, double v, double lo, double hi) {
  return require(path, v, v >= lo && v <= hi,
                 "in [" + formatBound(lo) + ", " + formatBound(hi) + "]");
}

// ---------------------------------------------------------------------------------------------
// Parsing and files

void throwErrors(const std::vector<std::string>& errors) {
  std::string all;
  for (const auto& e : errors) {
    if (!all.empty()) all += '\n';
    all += e;
  }
  throw ConfigError(all);
}

void parseText(const std::string& text, const std::string& source, google::protobuf::Message* msg) {
  CollectingErrorCollector collector(source);
  google::protobuf::TextFormat::Parser parser;
  parser.RecordErrorsTo(&collector);
  parser.AllowUnknownField(false);
  parser.AllowUnknownExtension(false);
  if (!parser.ParseFromString(text, msg)) {
    if (collector.errors().empty()) {
      throwErrors({source + ": not a valid " + msg->GetTypeName() + " text message"});
    }
    throwErrors(collector.errors());
  }
}

std::string readConfigFile(const std::string& path, const std::string& what) {
  // POSIX reads rather than an ifstream: a stream's read error surfaces as a raw
  // basic_filebuf::underflow exception from istreambuf_iterator, not as a ConfigError.
  const std::string prefix = path + ": cannot read " + what + ": ";
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw ConfigError(prefix + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw ConfigError(prefix + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw ConfigError(prefix + "is a directory");
  std::string text;
  char buf[8192];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ConfigError(prefix + "read error: " + std::strerror(errno));
    }
    if (n == 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    if (text.size() > kMaxConfigFileBytes) {
      throw ConfigError(prefix + "longer than " + std::to_string(kMaxConfigFileBytes) +
                        " bytes: not a config file");
    }
  }
  return text;
}

// ---------------------------------------------------------------------------------------------
// Conversions

quad::model::QuadrotorParams convertParams(const pb::QuadrotorParams& p, const std::string& path,
                                           Validator& v) {
  const std::string pre = path + ".";
  v.positive(pre + "g", p.g());
  v.positive(pre + "m", p.m());
  v.positive(pre + "l", p.l());
  v.positive(pre + "ix", p.ix());
  v.positive(pre + "iy", p.iy());
  v.positive(pre + "iz", p.iz());
  v.nonNegative(pre + "jr", p.jr());
  v.positive(pre + "thrust_factor_b", p.thrust_factor_b());
  v.positive(pre + "drag_factor_d", p.drag_factor_d());
  if (v.nonNegative(pre + "omega_min", p.omega_min())) {
    v.require(pre + "omega_max", p.omega_max(),
              std::isfinite(p.omega_max()) && p.omega_max() > p.omega_min(),
              "> " + pre + "omega_min (= " + formatDouble(p.omega_min()) + ") and finite");
  } else {
    v.positive(pre + "omega_max", p.omega_max());
  }
  quad::model::QuadrotorParams out;
  out.g = p.g();
  out.m = p.m();
  out.l = p.l();
  out.ix = p.ix();
  out.iy = p.iy();
  out.iz = p.iz();
  out.jr = p.jr();
  out.b = p.thrust_factor_b();
  out.d = p.drag_factor_d();
  out.omega_min = p.omega_min();
  out.omega_max = p.omega_max();
  return out;
}

quad::model::ActuatorModel convertActuator(pb::ActuatorModel a, const std::string& path,
                                           Validator& v) {
  switch (a) {
    case pb::ACTUATOR_IDEAL: return quad::model::ActuatorModel::kIdeal;
    case pb::ACTUATOR_ROTOR: return quad::model::ActuatorModel::kRotor;
  }
  v.fail(path + " = " + std::to_string(static_cast<int>(a)) +
         ": must be ACTUATOR_IDEAL or ACTUATOR_ROTOR");
  return quad::model::ActuatorModel::kIdeal;
}

quad::control::AltitudeConfig convertAltitude(const pb::AltitudeChannel& a, const std::string& path,
                                              Validator& v) {
  const std::string pre = path + ".";
  v.positive(pre + "q_z", a.q_z());
  v.nonNegative(pre + "q_zdot", a.q_zdot());
  v.positive(pre + "r", a.r());
  v.openClosed(pre + "min_tilt_cos", a.min_tilt_cos(), 0.0, 1.0);
  v.positive(pre + "max_thrust", a.max_thrust());
  quad::control::AltitudeConfig out;
  out.q_z = a.q_z();
  out.q_zdot = a.q_zdot();
  out.r = a.r();
  out.min_tilt_cos = a.min_tilt_cos();
  out.max_thrust = a.max_thrust();
  return out;
}

quad::model::State convertInitialState(const google::protobuf::RepeatedField<double>& values,
                                       const std::string& path, Validator& v) {
  if (values.empty()) return quad::model::paperInitialState();  // eq. (82)
  quad::model::State x0 = quad::model::State::Zero();
  if (values.size() != 12) {
    v.fail(path + " has " + std::to_string(values.size()) +
           " values: expected exactly 12 [x xdot y ydot z zdot phi phidot theta thetadot psi "
           "psidot]");
    return x0;
  }
  // Physical ranges (system.proto / experiment.proto), by kind of entry: 0 position, 1 velocity,
  // 2 Euler angle, 3 Euler-angle rate.
  static constexpr double kPi = 3.14159265358979323846;
  static constexpr double kLimit[4] = {kMaxInitialPosition, kMaxInitialVelocity, kPi,
                                       kMaxInitialAngularRate};
  const std::string range[4] = {"in [-" + formatBound(kMaxInitialPosition) + ", " +
                                    formatBound(kMaxInitialPosition) + "] [m]",
                                "in [-" + formatBound(kMaxInitialVelocity) + ", " +
                                    formatBound(kMaxInitialVelocity) + "] [m/s]",
                                "in [-pi, pi] [rad]",
                                "in [-" + formatBound(kMaxInitialAngularRate) + ", " +
                                    formatBound(kMaxInitialAngularRate) + "] [rad/s]"};
  for (int i = 0; i < 12; ++i) {
    const int kind = i < 6 ? (i % 2) : 2 + (i % 2);
    const double x = values.Get(i);
    v.require(indexed(path, i), x, std::abs(x) <= kLimit[kind], range[kind]);
    x0(i) = values.Get(i);
  }
  return x0;
}

quad::model::StateEnvelope convertStateEnvelope(const pb::StateEnvelope& e, const std::string& path,
                                                Validator& v) {
  constexpr double kMaxBound = 1e9;
  const std::string pre = path + ".";
  v.openClosed(pre + "max_abs_position_m", e.max_abs_position_m(), 0.0, kMaxBound);
  v.openClosed(pre + "max_abs_velocity_mps", e.max_abs_velocity_mps(), 0.0, kMaxBound);
  v.openClosed(pre + "max_abs_angle_rad", e.max_abs_angle_rad(), 0.0, kMaxBound);
  v.openClosed(pre + "max_abs_angular_rate_radps", e.max_abs_angular_rate_radps(), 0.0,
               kMaxBound);
  quad::model::StateEnvelope out;
  out.max_abs_position_m = e.max_abs_position_m();
  out.max_abs_velocity_mps = e.max_abs_velocity_mps();
  out.max_abs_angle_rad = e.max_abs_angle_rad();
  out.max_abs_angular_rate_radps = e.max_abs_angular_rate_radps();
  return out;
}

void checkInsideEnvelope(const quad::model::State& x0, const std::string& path,
                         const quad::model::StateEnvelope& envelope,
                         const std::string& envelope_path, Validator& v) {
  static constexpr const char* kBounds[4] = {"max_abs_position_m", "max_abs_velocity_mps",
                                             "max_abs_angle_rad", "max_abs_angular_rate_radps"};
  for (int i = 0; i < 12; ++i) {
    quad::model::State one = quad::model::State::Zero();
    one(i) = x0(i);
    const quad::model::EnvelopeViolation out = quad::model::checkEnvelope(one, envelope);
    if (!out) continue;
    const int bound = (i < 6 ? 0 : 2) + (i % 2);
    v.require(indexed(path, i), x0(i), false,
              std::string("finite and |") + quad::model::stateName(i) + "| <= " +
                  formatDouble(out.limit) + " " + quad::model::stateUnit(i) + " (" +
                  envelope_path + "." + kBounds[bound] + ")");
  }
}

bool isValidName(const std::string& name) {
  if (name.empty()) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
    if (!ok) return false;
  }
  return true;
}

bool checkWeightName(const pb::Weights& w, const std::string& path, bool required, Validator& v) {
  if (!w.has_name() || (required && w.name().empty())) {
    if (required) v.fail(path + " is missing or empty: must match [a-z0-9_]+");
    return false;
  }
  if (!isValidName(w.name())) {
    v.fail(path + " = \"" + w.name() + "\": must match [a-z0-9_]+");
    return false;
  }
  return true;
}

WeightDiagonals convertWeightDiagonals(const double* q, int nq, const std::string& qpath,
                                       const double* r, int nr, const std::string& rpath,
                                       Validator& v) {
  WeightDiagonals out{};
  out.q.fill(1.0);
  out.r.fill(1.0);

  // Q: 1 value (q * I6) or 6 values (diagonal); each >= 0 and finite, not all zero.
  if (nq != 1 && nq != 6) {
    v.fail(qpath + " has " + std::to_string(nq) +
           " values: expected 1 (Q = q*I6) or 6 (Q = diagonal)");
  } else {
    bool all_ok = true;
    bool any_positive = false;
    for (int k = 0; k < nq; ++k) {
      all_ok = v.nonNegative(indexed(qpath, k), q[k]) && all_ok;
      any_positive = any_positive || q[k] > 0.0;
    }
    if (all_ok && !any_positive) {
      v.fail(qpath + " is all zero: at least one value must be > 0");
    } else if (all_ok && nq == 6) {
      // (Q, A1) is detectable iff every angle is weighted: A1 is three double integrators, and
      // a zero angle weight leaves that integrator's mode at 0 unobservable.
      static constexpr const char* kAngles[] = {"phi", "theta", "psi"};
      for (int k = 0; k < 6; k += 2) {
        if (!(q[k] > 0.0)) {
          v.fail(indexed(qpath, k) + " = " + formatDouble(q[k]) + ": the weight on " +
                 kAngles[k / 2] +
                 " (entries 0, 2, 4 weigh the angles) must be > 0, else (Q, A1) is not "
                 "detectable and the Riccati equation has no stabilizing solution");
        }
      }
    }
    for (int k = 0; k < 6; ++k) out.q[static_cast<std::size_t>(k)] = q[nq == 1 ? 0 : k];
  }

  // R: 1 value (r * I3) or 3 values (diagonal); each > 0 and finite.
  if (nr != 1 && nr != 3) {
    v.fail(rpath + " has " + std::to_string(nr) +
           " values: expected 1 (R = r*I3) or 3 (R = diagonal)");
  } else {
    for (int k = 0; k < nr; ++k) v.positive(indexed(rpath, k), r[k]);
    for (int k = 0; k < 3; ++k) out.r[static_cast<std::size_t>(k)] = r[nr == 1 ? 0 : k];
  }
  return out;
}

quad::control::SdreWeights toSdreWeights(const WeightDiagonals& d) {
  quad::control::SdreWeights w;
  w.q.setZero();
  w.r.setZero();
  for (int k = 0; k < 6; ++k) w.q(k, k) = d.q[static_cast<std::size_t>(k)];
  for (int k = 0; k < 3; ++k) w.r(k, k) = d.r[static_cast<std::size_t>(k)];
  return w;
}

impair::JitterConfig convertJitter(const pb::Jitter& j, const std::string& path, Validator& v) {
  const std::string pre = path + ".";
  impair::JitterConfig out;
  switch (j.distribution_case()) {
    case pb::Jitter::DISTRIBUTION_NOT_SET: break;
    case pb::Jitter::kUniform:
      out.kind = impair::JitterKind::kUniform;
      v.closed(pre + "uniform.width_ms", j.uniform().width_ms(), 0.0, 10000.0);
      out.uniform_width_ms = j.uniform().width_ms();
      break;
    case pb::Jitter::kNormal:
      out.kind = impair::JitterKind::kNormal;
      v.closed(pre + "normal.stddev_ms", j.normal().stddev_ms(), 0.0, 10000.0);
      out.normal_stddev_ms = j.normal().stddev_ms();
      break;
    case pb::Jitter::kSpikes: {
      const pb::SpikeJitter& s = j.spikes();
      out.kind = impair::JitterKind::kSpikes;
      v.closed(pre + "spikes.probability", s.probability(), 0.0, 1.0);
      if (v.openClosed(pre + "spikes.min_ms", s.min_ms(), 0.0, 10000.0)) {
        v.require(pre + "spikes.max_ms", s.max_ms(),
                  s.max_ms() >= s.min_ms() && s.max_ms() <= 10000.0,
                  "in [" + pre + "spikes.min_ms (= " + formatDouble(s.min_ms()) +
                      "), 10000] [ms]");
      }
      v.openClosed(pre + "spikes.alpha", s.alpha(), 0.0, 10.0);
      out.spike_probability = s.probability();
      out.spike_min_ms = s.min_ms();
      out.spike_max_ms = s.max_ms();
      out.spike_alpha = s.alpha();
      break;
    }
  }
  return out;
}

impair::LossConfig convertLoss(const pb::Loss& loss, const std::string& path, Validator& v) {
  const std::string pre = path + ".";
  impair::LossConfig out;
  switch (loss.model_case()) {
    case pb::Loss::MODEL_NOT_SET: break;
    case pb::Loss::kIndependent:
      out.kind = impair::LossKind::kIndependent;
      v.closed(pre + "independent.probability", loss.independent().probability(), 0.0, 1.0);
      out.probability = loss.independent().probability();
      break;
    case pb::Loss::kGilbertElliott: {
      const pb::GilbertElliottLoss& g = loss.gilbert_elliott();
      const std::string ge = pre + "gilbert_elliott.";
      out.kind = impair::LossKind::kGilbertElliott;
      v.closed(ge + "p_good_to_bad", g.p_good_to_bad(), 0.0, 1.0);
      v.openClosed(ge + "p_bad_to_good", g.p_bad_to_good(), 0.0, 1.0);
      v.closed(ge + "loss_good", g.loss_good(), 0.0, 1.0);
      v.closed(ge + "loss_bad", g.loss_bad(), 0.0, 1.0);
      out.p_good_to_bad = g.p_good_to_bad();
      out.p_bad_to_good = g.p_bad_to_good();
      out.loss_good = g.loss_good();
      out.loss_bad = g.loss_bad();
      break;
    }
  }
  return out;
}

}  // namespace quad::config::detail
