// DDS-Security of the services (docs/security.md): an outsider without a certificate reads and
// changes nothing; each role may publish and subscribe only what its permissions grant; a bad
// keystore is refused at start-up with the file named. Real processes over real Fast DDS with
// the tests' keystore ($QUAD_DDS_KEYSTORE, made at build time by deploy/make_keystore.sh);
// domains 100-105, 107 and 108.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "common/config/system_config.h"
#include "common/control/sdre.h"
#include "common/model/quadrotor.h"
#include "common/sim/closed_loop.h"
#include "idl/control_command.h"
#include "idl/controller_swap.h"
#include "idl/plant_report.h"
#include "idl/vehicle_state.h"
#include "services/dds/dds_node.h"
#include "tests/process/process_util.h"
#include "tests/process/summary_util.h"

namespace {

using namespace std::chrono_literals;
using quad::services::DdsRole;
using quad::testing::ChildProcess;
using quad::testing::number;
using quad::testing::parseKeyValues;
using quad::testing::readFile;
using quad::testing::runToCompletion;
using quad::testing::ScopedTempDir;
namespace dds = eprosima::fastdds::dds;

std::string testKeystore() {
  const char* k = std::getenv("QUAD_DDS_KEYSTORE");
  return k != nullptr ? k : "";
}

// Counts the samples a reader receives from writers other than `own` (this participant's).
template <class Sample>
class CountingReader : public dds::DataReaderListener {
 public:
  void on_data_available(dds::DataReader* reader) override {
    Sample s;
    dds::SampleInfo info;
    while (reader->take_next_sample(&s, &info) == ReturnCodeOk()) {
      if (info.valid_data && info.publication_handle != own) ++count;
    }
  }
  eprosima::fastrtps::rtps::InstanceHandle_t own;
  static eprosima::fastrtps::types::ReturnCode_t ReturnCodeOk() {
    return eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  std::atomic<uint64_t> count{0};
};

// GIVEN plant and controller flying the paper's scenario in lockstep with DDS-Security, and an
// outsider on the same domain and vehicle partition without a certificate that reads every
// topic and, all along, writes states, a control u = 0 answering each of them, and swap requests
// to the modified law
// WHEN the flight ends
// THEN the outsider has received no sample, and the flight equals the offline run of the
// classic law to 1e-9 in every state, answered by the classic law in every cycle: nothing of
// the outsider was applied.
TEST(Security, AnOutsiderWithoutCertificateReadsNothingAndChangesNothing) {
  ASSERT_FALSE(testKeystore().empty()) << "the tests run with $QUAD_DDS_KEYSTORE";
  ScopedTempDir dir("quad_security_");
  const std::string domain = "100";
  {
    std::ofstream(dir.path() + "/system.pb.txt")
        << "plant { mode: PLANT_LOCKSTEP duration_s: 3 lockstep_resend_ms: 50 }\n"
        << "controller { initial_controller: CONTROLLER_CLASSIC }\n";
  }
  // The outsider: Fast DDS without DDS-Security, the project's own types and QoS.
  auto outsider = std::make_unique<quad::services::DdsNode>(
      quad::services::resolveDdsOptions(DdsRole::kPlant, domain, QUAD_PROFILES_FILE, "",
                                        /*insecure_flag=*/true),
      "outsider", quad::services::VehicleScope::of(1));
  CountingReader<quad::msg::VehicleState> states_read;
  CountingReader<quad::msg::ControlCommand> controls_read;
  CountingReader<quad::msg::ControllerStatus> status_read;
  CountingReader<quad::msg::PlantReport> reports_read;
  const auto mask = dds::StatusMask::data_available();
  outsider->createReader(quad::services::kVehicleStateTopic, {}, &states_read, mask);
  outsider->createReader(quad::services::kControlCommandTopic, {}, &controls_read, mask);
  outsider->createReader(quad::services::kControllerStatusTopic, {}, &status_read, mask);
  outsider->createReader(quad::services::kPlantReportTopic, {}, &reports_read, mask);
  dds::DataWriter* state_writer =
      outsider->createWriter(quad::services::kVehicleStateTopic, quad::services::Deadline{0.001});
  dds::DataWriter* control_writer =
      outsider->createWriter(quad::services::kControlCommandTopic, quad::services::Deadline{0.001});
  dds::DataWriter* swap_writer = outsider->createWriter(quad::services::kSwapRequestTopic);
  states_read.own = state_writer->get_instance_handle();
  controls_read.own = control_writer->get_instance_handle();

  const std::vector<std::string> common = {"--config",   dir.path() + "/system.pb.txt",
                                           "--domain",   domain,
                                           "--profiles", QUAD_PROFILES_FILE};
  std::vector<std::string> argv = {QUAD_CONTROLLER_BIN};
  argv.insert(argv.end(), common.begin(), common.end());
  ChildProcess controller;
  controller.start(argv, {}, dir.path() + "/controller.out", dir.path() + "/controller.err");
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> written{0};
  std::thread attack([&] {
    quad::msg::VehicleState s;
    s.vehicle_id(1);
    quad::msg::ControlCommand c;
    c.vehicle_id(1);
    quad::msg::SwapRequest r;
    r.vehicle_id(1);
    r.controller("modified");
    for (uint64_t k = 0; !stop.load(); ++k) {
      s.seq(k);
      s.x()[6] = 1.0;  // a state far from the flight's
      c.state_seq(k % 4000);
      c.state_stamp_ns(0);
      c.u({0.0, 0.0, 0.0, 0.0});
      state_writer->write(&s);
      control_writer->write(&c);
      if (k % 100 == 0) {
        r.request_id(k + 1);
        swap_writer->write(&r);
      }
      ++written;
      std::this_thread::sleep_for(1ms);
    }
  });
  argv = {QUAD_PLANT_BIN};
  argv.insert(argv.end(), common.begin(), common.end());
  argv.insert(argv.end(), {"--trajectory", dir.path() + "/trajectory.csv"});
  ChildProcess plant;
  plant.start(argv, {}, dir.path() + "/plant.out", dir.path() + "/plant.err");
  const auto plant_status = plant.waitFor(120s);
  stop = true;
  attack.join();
  controller.signal(SIGINT);
  const auto controller_status = controller.waitFor(20s);
  outsider->shutdown();
  ASSERT_EQ(plant_status, std::optional<int>(0)) << readFile(dir.path() + "/plant.err");
  ASSERT_EQ(controller_status, std::optional<int>(0)) << readFile(dir.path() + "/controller.err");

  EXPECT_GE(written.load(), 500u) << "the outsider attacked during the flight";
  EXPECT_EQ(states_read.count.load(), 0u);
  EXPECT_EQ(controls_read.count.load(), 0u);
  EXPECT_EQ(status_read.count.load(), 0u);
  EXPECT_EQ(reports_read.count.load(), 0u);

  const auto cfg = quad::config::loadSystemConfig(dir.path() + "/system.pb.txt");
  const quad::model::Quadrotor model(cfg.params, cfg.actuator);
  quad::control::ClassicSdre law(cfg.params, cfg.controller.weights, cfg.controller.altitude);
  const auto offline =
      quad::sim::simulate(model, law, cfg.plant.x0, cfg.loop.dt_s, cfg.plant.steps);
  const auto rows = quad::testing::readTrajectoryCsv(dir.path() + "/trajectory.csv");
  ASSERT_EQ(rows.size(), offline.x.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    ASSERT_EQ(rows[k].seq, static_cast<long>(k));
    if (k + 1 < rows.size()) {
      ASSERT_EQ(rows[k].controller, "classic") << "cycle " << k;
    }
    for (int i = 0; i < 12; ++i) worst = std::max(worst, std::abs(rows[k].x[i] - offline.x[k](i)));
  }
  EXPECT_LE(worst, 1e-9) << "largest state difference from the offline run";
  const auto ctl = parseKeyValues(readFile(dir.path() + "/controller.out"));
  EXPECT_EQ(number(ctl, "swap_requests_received"), 0);
  EXPECT_EQ(number(ctl, "states_rejected"), 0);
  EXPECT_EQ(number(ctl, "seq_jumps"), 0);
}

// What each role's permissions (deploy/make_keystore.sh) allow: a writer or a reader of a topic
// is created exactly when the role may publish or subscribe it; anything else is refused by the
// access control plugin with an error naming the role's permissions file.
TEST(Security, EachRoleCreatesExactlyTheWritersAndReadersItsPermissionsGrant) {
  ASSERT_FALSE(testKeystore().empty());
  struct Grant {
    DdsRole role;
    std::vector<const quad::services::TopicSpec*> publish, subscribe;
  };
  using namespace quad::services;
  const std::vector<Grant> grants = {
      {DdsRole::kPlant, {&kVehicleStateTopic, &kPlantReportTopic}, {&kControlCommandTopic}},
      {DdsRole::kController,
       {&kControlCommandTopic, &kControllerStatusTopic},
       {&kVehicleStateTopic, &kSwapRequestTopic}},
      {DdsRole::kMonitor,
       {},
       {&kVehicleStateTopic, &kControlCommandTopic, &kControllerStatusTopic, &kPlantReportTopic}},
      {DdsRole::kOperator, {&kSwapRequestTopic}, {&kControllerStatusTopic, &kPlantReportTopic}},
  };
  const auto has = [](const std::vector<const TopicSpec*>& v, const TopicSpec* t) {
    return std::find(v.begin(), v.end(), t) != v.end();
  };
  for (const Grant& g : grants) {
    DdsNode node(resolveDdsOptions(g.role, "101", QUAD_PROFILES_FILE), "role_test",
                 VehicleScope::of(1));
    for (const TopicSpec* t : kTopics) {
      const std::string what = std::string(roleName(g.role)) + " on " + t->name;
      bool writer_made = false, reader_made = false;
      std::string writer_error, reader_error;
      try {
        writer_made = node.createWriter(*t, Deadline{0.001}) != nullptr;
      } catch (const DdsError& e) {
        writer_error = e.what();
      }
      try {
        reader_made = node.createReader(*t) != nullptr;
      } catch (const DdsError& e) {
        reader_error = e.what();
      }
      EXPECT_EQ(writer_made, has(g.publish, t)) << "writer, " << what << ": " << writer_error;
      EXPECT_EQ(reader_made, has(g.subscribe, t)) << "reader, " << what << ": " << reader_error;
      const std::string permissions = std::string(roleName(g.role)) + "/permissions.p7s";
      if (!writer_made) {
        EXPECT_NE(writer_error.find(permissions), std::string::npos) << writer_error;
      }
      if (!reader_made) {
        EXPECT_NE(reader_error.find(permissions), std::string::npos) << reader_error;
      }
    }
    node.shutdown();
  }
}

// A keystore made by deploy/make_keystore.sh into `dir` with `env` (e.g. validity dates).
void makeKeystore(const std::string& dir, const quad::testing::EnvVars& env = {}) {
  const auto r =
      runToCompletion({"bash", QUAD_SOURCE_DIR "/deploy/make_keystore.sh", dir}, env, 120s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
}

// quad_controller started with `args` (and the environment `env` on top of a clean one): its
// exit status and stderr. The controller checks its keystore before it joins the domain.
quad::testing::RunResult controllerWith(const std::vector<std::string>& args,
                                        const quad::testing::EnvVars& env = {}) {
  std::vector<std::string> argv = {QUAD_CONTROLLER_BIN, "--domain", "102"};
  argv.insert(argv.end(), args.begin(), args.end());
  quad::testing::EnvVars e = env;
  // Not the tests' keystore: each case chooses its own.
  if (e.count("QUAD_DDS_KEYSTORE") == 0) e["QUAD_DDS_KEYSTORE"] = "";
  return runToCompletion(argv, e, 30s);
}

void expectRefused(const quad::testing::RunResult& r, const std::vector<std::string>& needles) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  for (const auto& n : needles)
    EXPECT_NE(r.err.find(n), std::string::npos) << n << " in:\n" << r.err;
}

// GIVEN keystores whose controller identity is expired, not yet valid, of another keystore's CA,
// paired with another role's permissions, or whose governance was altered after signing
// WHEN the controller starts with one
// THEN it exits 2 before joining the domain, naming the file and the fault.
TEST(Security, ABadKeystoreIsRefusedWithTheFileNamed) {
  ScopedTempDir tmp("quad_keystores_");
  const std::string good = testKeystore();
  ASSERT_FALSE(good.empty());
  namespace fs = std::filesystem;
  const auto copy = [&](const std::string& name) {
    const std::string d = tmp.path() + "/" + name;
    fs::copy(good, d, fs::copy_options::recursive);
    return d;
  };

  const std::string expired = tmp.path() + "/expired";
  makeKeystore(expired, {{"KEYSTORE_NOT_BEFORE", "20200101000000Z"},
                         {"KEYSTORE_NOT_AFTER", "20210101000000Z"}});
  expectRefused(controllerWith({"--keystore", expired}),
                {expired + "/controller/cert.pem", "certificate expired on Jan  1 00:00:00 2021"});

  const std::string future = tmp.path() + "/future";
  makeKeystore(future, {{"KEYSTORE_NOT_BEFORE", "20991231000000Z"},
                        {"KEYSTORE_NOT_AFTER", "21001231000000Z"}});
  expectRefused(controllerWith({"--keystore", future}),
                {future + "/controller/cert.pem", "not valid before"});

  // Another keystore's controller identity (its own CA) in a copy of the good one.
  const std::string other = tmp.path() + "/other";
  makeKeystore(other);
  const std::string foreign = copy("foreign");
  for (const char* f : {"cert.pem", "key.pem"}) {
    fs::copy_file(other + "/controller/" + f, foreign + "/controller/" + f,
                  fs::copy_options::overwrite_existing);
  }
  expectRefused(controllerWith({"--keystore", foreign}),
                {foreign + "/controller/cert.pem", "not signed by the keystore's CA"});

  // A key that is not the certificate's.
  const std::string wrong_key = copy("wrong_key");
  fs::copy_file(good + "/plant/key.pem", wrong_key + "/controller/key.pem",
                fs::copy_options::overwrite_existing);
  expectRefused(controllerWith({"--keystore", wrong_key}),
                {wrong_key + "/controller/key.pem", "is not the private key of"});

  // The plant's permissions given to the controller's identity.
  const std::string swapped = copy("swapped");
  fs::copy_file(good + "/plant/permissions.p7s", swapped + "/controller/permissions.p7s",
                fs::copy_options::overwrite_existing);
  expectRefused(controllerWith({"--keystore", swapped}),
                {swapped + "/controller/permissions.p7s", "grants 'CN=quad_sdre_plant"});

  // Governance altered after signing (an unauthenticated participant allowed).
  const std::string altered = copy("altered");
  {
    std::string text = readFile(altered + "/governance.p7s");
    const std::string from = "<allow_unauthenticated_participants>false";
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, from.size(), "<allow_unauthenticated_participants>true ");
    std::ofstream(altered + "/governance.p7s", std::ios::trunc) << text;
  }
  expectRefused(controllerWith({"--keystore", altered}),
                {altered + "/governance.p7s", "is not signed by the keystore's CA"});

  // A file missing.
  const std::string missing = copy("missing");
  fs::remove(missing + "/ca.pem");
  expectRefused(controllerWith({"--keystore", missing}), {missing + "/ca.pem", "does not exist"});
}

// Security is on by default: no keystore is an error that says how to make one or how to opt
// out; the opt-out is explicit and unambiguous.
TEST(Security, WithoutAKeystoreAServiceRefusesToStartUnlessToldInsecure) {
  expectRefused(controllerWith({}), {"DDS-Security is on and no keystore is given",
                                     "deploy/make_keystore.sh", "--insecure"});
  expectRefused(controllerWith({"--keystore", "/nonexistent/keystore"}),
                {"--keystore = '/nonexistent/keystore': not a keystore directory"});
  expectRefused(controllerWith({"--keystore", testKeystore(), "--insecure"}),
                {"give one of them, not both"});
  expectRefused(controllerWith({}, {{"QUAD_DDS_INSECURE", "yes"}}),
                {"$QUAD_DDS_INSECURE = 'yes': allowed values are 1"});
  // Explicitly insecure, or with the keystore from the environment, it starts (and stops
  // cleanly on SIGINT).
  for (const quad::testing::EnvVars& env :
       {quad::testing::EnvVars{{"QUAD_DDS_INSECURE", "1"}},
        quad::testing::EnvVars{{"QUAD_DDS_KEYSTORE", testKeystore()}}}) {
    ChildProcess c;
    ScopedTempDir d("quad_insecure_");
    quad::testing::EnvVars e = env;
    if (e.count("QUAD_DDS_KEYSTORE") == 0) e["QUAD_DDS_KEYSTORE"] = "";
    c.start({QUAD_CONTROLLER_BIN, "--domain", "103"}, e, d.path() + "/out", d.path() + "/err");
    ASSERT_TRUE(quad::testing::waitForFileContains(d.path() + "/err", "law at start-up", 30s))
        << readFile(d.path() + "/err");
    c.signal(SIGINT);
    EXPECT_EQ(c.waitFor(20s), std::optional<int>(0)) << readFile(d.path() + "/err");
  }
}

// Starts a controller with the tests' keystore on `domain` (and `extra` arguments), its output
// in dir/controller.out and dir/controller.err, and waits up to 30 s for its law.
::testing::AssertionResult startSecureController(ChildProcess* controller, const std::string& dir,
                                                 const std::string& domain,
                                                 const std::vector<std::string>& extra = {}) {
  std::vector<std::string> argv = {QUAD_CONTROLLER_BIN, "--domain", domain};
  argv.insert(argv.end(), extra.begin(), extra.end());
  controller->start(argv, {}, dir + "/controller.out", dir + "/controller.err");
  if (quad::testing::waitForFileContains(dir + "/controller.err", "law at start-up", 30s)) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "no law within 30 s:\n"
                                       << readFile(dir + "/controller.err");
}

// quad_flood on `domain` with the identities of keystore `other`, its own profiles, and `args`.
std::vector<std::string> floodCommand(const std::string& domain, const std::string& other,
                                      const std::vector<std::string>& args) {
  const std::string profiles = std::string(QUAD_SOURCE_DIR) + "/tests/tools/quad_flood_qos.xml";
  std::vector<std::string> argv = {QUAD_FLOOD_BIN, "--domain",   domain,
                                   "--keystore",   other,       "--profiles", profiles};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

// GIVEN a controller with the tests' keystore WHEN a participant with a valid identity of another
// keystore (another CA) tries to publish states for 15 s THEN no reader of the controller matches
// it, the controller receives nothing, and both sides count (and log) the refusal once: the side
// that verified the other's certificate at once, the side whose handshake went unanswered after
// about 10 s (deploy/fastdds_patches/0006; which side is which depends on who began).
TEST(Security, AParticipantOfAnotherCaIsRefusedAndCountedOnBothSides) {
  ScopedTempDir tmp("quad_other_ca_");
  const std::string other = tmp.path() + "/other";
  makeKeystore(other);
  ChildProcess controller;
  ASSERT_TRUE(startSecureController(&controller, tmp.path(), "104"));
  const auto r = runToCompletion(
      {QUAD_HOSTILE_BIN, "--domain", "104", "--keystore", other, "--topic", "quad/vehicle_state",
       "--kind", "random", "--count", "5", "--wait", "15", "--readers", "1"},
      {}, 60s);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("fewer than 1 readers"), std::string::npos) << r.err;
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  const auto kv = parseKeyValues(readFile(tmp.path() + "/controller.out"));
  const auto hostile_kv = parseKeyValues(r.out);
  EXPECT_EQ(number(kv, "states_received"), 0);
  EXPECT_EQ(number(kv, "malformed_samples"), 0);
  // Once each: a refused participant's resent handshake messages are not verified (nor told)
  // again.
  EXPECT_EQ(number(kv, "unauthorized_participants"), 1) << readFile(tmp.path() + "/controller.err");
  EXPECT_EQ(number(hostile_kv, "unauthorized_participants"), 1) << r.err;
  EXPECT_NE(readFile(tmp.path() + "/controller.err").find("failed DDS-Security authentication"),
            std::string::npos)
      << readFile(tmp.path() + "/controller.err");
}

// GIVEN a controller with the tests' keystore WHEN a participant with the plant's own identity
// (certificate and key of the tests' CA) but governance and permissions signed by another CA
// (forged permissions: the same text, another signer, its keystore's permissions_ca.pem) tries
// to publish states THEN the handshake succeeds and access control refuses it: no reader of the
// controller matches, the controller receives nothing, and both sides count the refusal once.
TEST(Security, AParticipantWithForgedPermissionsIsRefusedAndCountedOnBothSides) {
  namespace fs = std::filesystem;
  ScopedTempDir tmp("quad_forged_");
  const std::string other = tmp.path() + "/other", forged = tmp.path() + "/forged";
  makeKeystore(other);
  const std::string good = testKeystore();
  fs::create_directories(forged + "/plant");
  fs::copy_file(good + "/ca.pem", forged + "/ca.pem");
  fs::copy_file(good + "/plant/cert.pem", forged + "/plant/cert.pem");
  fs::copy_file(good + "/plant/key.pem", forged + "/plant/key.pem");
  fs::copy_file(other + "/ca.pem", forged + "/permissions_ca.pem");
  fs::copy_file(other + "/governance.p7s", forged + "/governance.p7s");
  const auto signed_permissions = runToCompletion(
      {"openssl", "smime", "-sign", "-in", good + "/plant/permissions.xml", "-text", "-out",
       forged + "/plant/permissions.p7s", "-signer", other + "/ca.pem", "-inkey",
       other + "/ca_key.pem"},
      {}, 30s);
  ASSERT_EQ(signed_permissions.exit_code, 0) << signed_permissions.err;

  ChildProcess controller;
  ASSERT_TRUE(startSecureController(&controller, tmp.path(), "111"));
  const auto r = runToCompletion(
      {QUAD_HOSTILE_BIN, "--domain", "111", "--keystore", forged, "--role", "plant", "--topic",
       "quad/vehicle_state", "--kind", "random", "--count", "5", "--wait", "15", "--readers", "1"},
      {}, 60s);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("fewer than 1 readers"), std::string::npos) << r.err;
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  const std::string controller_err = readFile(tmp.path() + "/controller.err");
  const auto kv = parseKeyValues(readFile(tmp.path() + "/controller.out"));
  EXPECT_EQ(number(kv, "states_received"), 0);
  EXPECT_EQ(number(kv, "unauthorized_participants"), 1) << controller_err;
  EXPECT_EQ(number(parseKeyValues(r.out), "unauthorized_participants"), 1) << r.err;
  EXPECT_NE(controller_err.find("failed DDS-Security authentication"), std::string::npos)
      << controller_err;
  // Refused for its permissions (Fast DDS's access control), not for its identity.
  EXPECT_NE(controller_err.find("Error validating remote permissions"), std::string::npos)
      << controller_err;
  if (::testing::Test::HasFailure()) tmp.keep();
}

// GIVEN a controller with the tests' keystore WHEN participants of another CA come and go, 10 a
// second for 3 s, each gone 1 s after it came (quad_flood), THEN the controller counts each it
// discovered once: as refused (it verified the certificate), as left before it authenticated
// (its handshake went unanswered, and the participant left before patch 0006's 10 s) or as
// beyond the admission limit, and logs it. Without the second count the side whose handshake goes
// unanswered saw none of the flood.
TEST(Security, AFloodOfShortLivedForeignParticipantsIsCountedByTheService) {
  ScopedTempDir tmp("quad_flood_");
  const std::string other = tmp.path() + "/other";
  makeKeystore(other);
  ChildProcess controller;
  ASSERT_TRUE(startSecureController(&controller, tmp.path(), "107"));
  const auto r = runToCompletion(
      floodCommand("107", other, {"--rate", "10", "--duration", "3", "--lifetime", "1"}), {}, 60s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const auto flood_kv = parseKeyValues(r.out);
  const double created = number(flood_kv, "participants_created");
  // Under the sanitizers a secure participant takes longer to create than the period.
  EXPECT_GE(created, 5) << r.out;
  // The controller drops a participant 5 s after its last announcement at the latest (the
  // profile's lease): wait that long, so that every flood participant has left.
  std::this_thread::sleep_for(6s);
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  const std::string err = readFile(tmp.path() + "/controller.err");
  const auto kv = parseKeyValues(readFile(tmp.path() + "/controller.out"));
  const double refused = number(kv, "unauthorized_participants");
  const double left = number(kv, "participants_left_unauthenticated");
  // Those beyond the admission limit (discovery defaults: 20 at once, then 5 a second) are
  // ignored without a handshake and counted as such, each once (its lifetime is shorter than
  // the hold).
  const double limited = number(kv, "participants_rate_limited");
  // Each once at most; most of them at all (one that left before the controller discovered
  // it is in none of the counts).
  EXPECT_LE(refused + left + limited, created) << err;
  EXPECT_GE(refused + left + limited, created / 2)
      << "refused " << refused << ", left " << left << ", rate-limited " << limited << "\n"
      << err;
  if (left > 0) {
    EXPECT_NE(err.find("before it authenticated"), std::string::npos) << err;
  }
  if (refused > 0) {
    EXPECT_NE(err.find("failed DDS-Security authentication"), std::string::npos) << err;
  }
  EXPECT_EQ(number(kv, "states_received"), 0);
}

// Writes a system config with only the discovery section to `path`.
void writeDiscoveryConfig(const std::string& path, double per_s, int burst, double hold_s) {
  std::ofstream(path) << "discovery { new_participants_per_s: " << per_s
                      << " new_participant_burst: " << burst << " rate_limited_hold_s: " << hold_s
                      << " }\n";
}

// GIVEN a secure controller that admits 1 new participant at once and then 1 every 10 s
// (discovery section), holding the others off for 10 s, WHEN participants of another CA come
// and go, 10 a second for 3 s (quad_flood) THEN it begins or answers at most 2 handshakes (the
// burst, and the token gained while the flood lasts; each counted as refused or as left before
// it authenticated) and ignores the others without any, each counted once as rate-limited and
// logged; it receives nothing. The admission limit bounds what a flood of newcomers costs.
TEST(Security, AFloodBeyondTheAdmissionLimitIsIgnoredWithoutHandshakes) {
  ScopedTempDir tmp("quad_admission_");
  const std::string other = tmp.path() + "/other";
  makeKeystore(other);
  writeDiscoveryConfig(tmp.path() + "/limit.pb.txt", 0.1, 1, 10.0);
  ChildProcess controller;
  ASSERT_TRUE(startSecureController(&controller, tmp.path(), "113",
                                    {"--config", tmp.path() + "/limit.pb.txt"}));
  const auto r = runToCompletion(
      floodCommand("113", other, {"--rate", "10", "--duration", "3", "--lifetime", "1"}), {}, 60s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const double created = number(parseKeyValues(r.out), "participants_created");
  EXPECT_GE(created, 5) << r.out;
  std::this_thread::sleep_for(6s);  // every flood participant gone (5 s lease)
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  const std::string err = readFile(tmp.path() + "/controller.err");
  const auto kv = parseKeyValues(readFile(tmp.path() + "/controller.out"));
  const double handshakes =
      number(kv, "unauthorized_participants") + number(kv, "participants_left_unauthenticated");
  const double limited = number(kv, "participants_rate_limited");
  EXPECT_LE(handshakes, 2) << err;
  EXPECT_GE(limited, created - 2 - created / 2) << err;
  EXPECT_GE(limited, 1) << err;
  EXPECT_LE(handshakes + limited, created) << err;
  EXPECT_NE(err.find("beyond the admission limit of 0.1 new participants a second"),
            std::string::npos)
      << err;
  EXPECT_EQ(number(kv, "states_received"), 0);
}

// GIVEN a secure controller that admits 1 new participant at once and then 1 every 10 s,
// holding the others off for 1 s, and a first quadctl that took the one token WHEN a second
// quadctl asks for the status at once THEN the controller refuses its discovery once (counted,
// logged), hears it again at an announcement after the hold (Fast DDS patch 0014: an ignored
// participant is not ignored for good), admits it with the token of the returning participants'
// bucket, and answers it: an honest newcomer beyond the limit is delayed, not locked out.
TEST(Security, AParticipantBeyondTheAdmissionLimitIsHeardAgainAfterTheHold) {
  ScopedTempDir tmp("quad_admission_hold_");
  writeDiscoveryConfig(tmp.path() + "/limit.pb.txt", 0.1, 1, 1.0);
  ChildProcess controller;
  ASSERT_TRUE(startSecureController(&controller, tmp.path(), "114",
                                    {"--config", tmp.path() + "/limit.pb.txt"}));
  const std::vector<std::string> status = {QUAD_QUADCTL_BIN, "--domain", "114",
                                           "--timeout",      "40",       "status"};
  const auto first = runToCompletion(status, {}, 60s);
  ASSERT_EQ(first.exit_code, 0) << first.out << first.err;
  const auto second = runToCompletion(status, {}, 60s);
  EXPECT_EQ(second.exit_code, 0) << second.out << second.err;
  EXPECT_EQ(parseKeyValues(second.out)["active_controller"], "classic") << second.out;
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  const std::string err = readFile(tmp.path() + "/controller.err");
  const auto kv = parseKeyValues(readFile(tmp.path() + "/controller.out"));
  // The second quadctl was refused once (the first took the only newcomer's token), and
  // admitted when it came back.
  EXPECT_EQ(number(kv, "participants_rate_limited"), 1) << err;
  EXPECT_NE(err.find("beyond the admission limit"), std::string::npos) << err;
}

// GIVEN a controller whose profiles let it know 4 participants at once (deploy/dds/quad_qos.xml
// with its total_participants maximum of 128 set to 4) WHEN 10 participants of another CA stay
// on the domain for 4 s (quad_flood) THEN the controller knows, and so counts as refused or as
// left before they authenticated, at most the 3 that fit beside itself (with 128 it counts
// them all: AFloodOfShortLivedForeignParticipantsIsCountedByTheService), and it stops cleanly.
TEST(Security, AFullParticipantTableBoundsWhatAFloodMakesAServiceKeep) {
  ScopedTempDir tmp("quad_table_");
  const std::string other = tmp.path() + "/other";
  makeKeystore(other);
  std::string profiles = readFile(QUAD_PROFILES_FILE);
  const std::string shipped = "<maximum>128</maximum>";
  const std::size_t at = profiles.find(shipped);
  ASSERT_NE(at, std::string::npos) << "the shipped profiles no longer bound the participants";
  profiles.replace(at, shipped.size(), "<maximum>4</maximum>");
  const std::string small = tmp.path() + "/quad_qos_4.xml";
  std::ofstream(small) << profiles;
  ChildProcess controller;
  ASSERT_TRUE(startSecureController(&controller, tmp.path(), "108", {"--profiles", small}));
  const auto r = runToCompletion(floodCommand("108", other,
                                              {"--rate", "20", "--duration", "4", "--lifetime",
                                               "10", "--max-alive", "10"}),
                                 {}, 60s);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // At least twice what fits, also when the sanitizers slow the creations down.
  EXPECT_GE(number(parseKeyValues(r.out), "participants_created"), 6) << r.out;
  // All 10 leave together when the flood ends; wait for the controller to see them go.
  std::this_thread::sleep_for(3s);
  controller.signal(SIGINT);
  ASSERT_EQ(controller.waitFor(20s), std::optional<int>(0));
  const std::string err = readFile(tmp.path() + "/controller.err");
  const auto kv = parseKeyValues(readFile(tmp.path() + "/controller.out"));
  const double known =
      number(kv, "unauthorized_participants") + number(kv, "participants_left_unauthenticated");
  EXPECT_GE(known, 1) << err;
  EXPECT_LE(known, 3) << err;
  EXPECT_EQ(number(kv, "states_received"), 0);
}

// GIVEN a lockstep flight of vehicle 1 and, on the same domain, a controller of vehicle 2
// WHEN vehicle 1 flies 1 s THEN the controller of vehicle 2 has received no state at all (its
// partition, quad_vehicle_2, matches no writer of vehicle 1), while vehicle 1's controller
// answered every one.
TEST(Security, AControllerReceivesOnlyItsOwnVehiclesStates) {
  ScopedTempDir tmp("quad_partition_");
  const auto config = [&](int vehicle) {
    const std::string path = tmp.path() + "/v" + std::to_string(vehicle) + ".pb.txt";
    std::ofstream(path) << "vehicle_id: " << vehicle
                        << "\nplant { mode: PLANT_LOCKSTEP duration_s: 1 }\n";
    return path;
  };
  const std::string v1 = config(1), v2 = config(2);
  ChildProcess c1, c2, plant;
  c1.start({QUAD_CONTROLLER_BIN, "--domain", "105", "--config", v1}, {}, tmp.path() + "/c1.out",
           tmp.path() + "/c1.err");
  c2.start({QUAD_CONTROLLER_BIN, "--domain", "105", "--config", v2}, {}, tmp.path() + "/c2.out",
           tmp.path() + "/c2.err");
  ASSERT_TRUE(quad::testing::waitForFileContains(tmp.path() + "/c2.err", "law at start-up", 30s));
  plant.start({QUAD_PLANT_BIN, "--domain", "105", "--config", v1}, {}, tmp.path() + "/p.out",
              tmp.path() + "/p.err");
  ASSERT_EQ(plant.waitFor(120s), std::optional<int>(0)) << readFile(tmp.path() + "/p.err");
  c1.signal(SIGINT);
  c2.signal(SIGINT);
  ASSERT_EQ(c1.waitFor(20s), std::optional<int>(0));
  ASSERT_EQ(c2.waitFor(20s), std::optional<int>(0));
  const auto k1 = parseKeyValues(readFile(tmp.path() + "/c1.out"));
  const auto k2 = parseKeyValues(readFile(tmp.path() + "/c2.out"));
  EXPECT_GE(number(k1, "states_received"), 1000);
  EXPECT_EQ(number(k2, "states_received"), 0);
  EXPECT_EQ(number(k2, "states_rejected"), 0);
}

}  // namespace
