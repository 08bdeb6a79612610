// The control writers' registry (conflicts of equal ownership strength) and the in-command
// tracker (takeovers): pure logic of services/dds/control_writers.h and in_command.h.

#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

#include "services/dds/control_writers.h"
#include "services/dds/in_command.h"

namespace {

using quad::services::ControlWriterInfo;
using quad::services::ControlWriterRegistry;
using quad::services::InCommandTracker;
using quad::services::WriterId;

WriterId idOf(uint8_t n) {
  WriterId id{};
  id[0] = 0x01;
  id[1] = 0x0f;
  id[15] = n;
  return id;
}

ControlWriterInfo writer(uint8_t n, const std::string& name, uint32_t vehicle, uint32_t strength) {
  ControlWriterInfo w;
  w.id = idOf(n);
  w.name = name;
  w.has_vehicle = true;
  w.vehicle_id = vehicle;
  w.strength = strength;
  return w;
}

TEST(ControlWriterUserData, RoundTripsNameAndVehicle) {
  const std::string data = quad::services::controlWriterUserData("standby-1", 7);
  EXPECT_EQ(data, "quad-controller=standby-1;vehicle=7");
  const auto parsed = quad::services::parseControlWriterUserData(data);
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->name, "standby-1");
  EXPECT_EQ(parsed->vehicle_id, 7u);
}

TEST(ControlWriterUserData, RefusesWhatIsNotOurs) {
  for (const char* bad :
       {"", "quad-idl=abc", "quad-controller=", "quad-controller=x", "quad-controller=x;vehicle=",
        "quad-controller=x;vehicle=1a", "quad-controller=;vehicle=1",
        "quad-controller=x;vehicle=4294967296", "quad-controller=x;vehicle=99999999999"}) {
    EXPECT_FALSE(quad::services::parseControlWriterUserData(bad).has_value()) << bad;
  }
  const auto max = quad::services::parseControlWriterUserData("quad-controller=x;vehicle=4294967295");
  ASSERT_TRUE(max.has_value());
  EXPECT_EQ(max->vehicle_id, 4294967295u);
}

TEST(ControlWriterUserData, CutsLongNames) {
  const std::string longname(100, 'n');
  const auto parsed = quad::services::parseControlWriterUserData(
      quad::services::controlWriterUserData(longname, 1));
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->name.size(), quad::services::kMaxControllerNameLength);
}

TEST(ControlWriterRegistry, EqualStrengthOfOneVehicleIsAConflictNamingBoth) {
  ControlWriterRegistry r;
  EXPECT_TRUE(r.add(writer(1, "primary", 1, 100)).empty());
  EXPECT_TRUE(r.add(writer(2, "standby", 1, 50)).empty());
  EXPECT_TRUE(r.add(writer(3, "other-vehicle", 2, 100)).empty());  // another vehicle
  const auto conflicts = r.add(writer(4, "second-primary", 1, 100));
  ASSERT_EQ(conflicts.size(), 1u);
  EXPECT_EQ(conflicts[0].first, "primary");
  EXPECT_EQ(conflicts[0].second, "second-primary");
  EXPECT_EQ(conflicts[0].vehicle_id, 1u);
  EXPECT_EQ(conflicts[0].strength, 100u);
  EXPECT_EQ(r.conflicts(), 1u);
  EXPECT_EQ(r.seen(), 4u);
}

TEST(ControlWriterRegistry, QosUpdateIsNotCountedTwiceButANewStrengthIs) {
  ControlWriterRegistry r;
  r.add(writer(1, "a", 1, 100));
  EXPECT_EQ(r.add(writer(2, "b", 1, 100)).size(), 1u);
  EXPECT_TRUE(r.add(writer(2, "b", 1, 100)).empty());  // same writer, same strength
  EXPECT_TRUE(r.add(writer(2, "b", 1, 60)).empty());   // resolved
  EXPECT_EQ(r.add(writer(2, "b", 1, 100)).size(), 1u);  // conflicting again
  EXPECT_EQ(r.conflicts(), 2u);
  EXPECT_EQ(r.seen(), 2u);
  EXPECT_EQ(r.find(idOf(2))->strength, 100u);
}

TEST(ControlWriterRegistry, WritersWithoutIdentityConflictWithNone) {
  ControlWriterRegistry r;
  r.add(writer(1, "a", 1, 0));
  ControlWriterInfo anonymous;
  anonymous.id = idOf(9);
  anonymous.name = quad::services::writerIdText(anonymous.id);
  anonymous.strength = 0;
  EXPECT_TRUE(r.add(anonymous).empty());
  EXPECT_EQ(r.nameOf(idOf(9)), anonymous.name);
  EXPECT_EQ(r.nameOf(idOf(1)), "a");
}

TEST(ControlWriterRegistry, RemovedWritersNoLongerConflictAndUnknownIdsAreNamedByGuid) {
  ControlWriterRegistry r;
  r.add(writer(1, "a", 1, 100));
  r.remove(idOf(1));
  r.remove(idOf(42));  // unknown: no-op
  EXPECT_TRUE(r.add(writer(2, "b", 1, 100)).empty());
  EXPECT_FALSE(r.find(idOf(1)).has_value());
  EXPECT_EQ(r.nameOf(idOf(1)), quad::services::writerIdText(idOf(1)));
  EXPECT_EQ(quad::services::writerIdText(idOf(1)).size(), 33u);  // 32 hex digits and '|'
}

TEST(ControlWriterRegistry, IsBounded) {
  ControlWriterRegistry r;
  for (std::size_t i = 0; i < ControlWriterRegistry::kMaxWriters + 5; ++i) {
    r.add(writer(static_cast<uint8_t>(i), "w" + std::to_string(i), 1,
                 static_cast<uint32_t>(i + 1)));
  }
  EXPECT_EQ(r.writers().size(), ControlWriterRegistry::kMaxWriters);
  EXPECT_EQ(r.overflows(), 5u);
  EXPECT_EQ(r.seen(), ControlWriterRegistry::kMaxWriters);
}

TEST(InCommandTracker, CountsChangesOfTheWriterAppliedNotItsControls) {
  InCommandTracker t;
  EXPECT_FALSE(t.current().valid);
  const auto first = t.onApplied(idOf(1), 0, 1000);
  ASSERT_TRUE(first.has_value());
  EXPECT_FALSE(first->had_previous);  // the first in command is no takeover
  for (uint64_t seq = 1; seq <= 100; ++seq) EXPECT_FALSE(t.onApplied(idOf(1), seq, 0));
  const auto takeover = t.onApplied(idOf(2), 106, 2000);  // 101..105 without a control
  ASSERT_TRUE(takeover.has_value());
  EXPECT_TRUE(takeover->had_previous);
  EXPECT_EQ(takeover->from, idOf(1));
  EXPECT_EQ(takeover->to, idOf(2));
  EXPECT_EQ(takeover->seq, 106u);
  EXPECT_EQ(takeover->cycles_without_control, 5u);
  const auto c = t.current();
  EXPECT_TRUE(c.valid);
  EXPECT_EQ(c.writer, idOf(2));
  EXPECT_EQ(c.since_seq, 106u);
  EXPECT_EQ(c.since_ns, 2000);
  EXPECT_EQ(c.takeovers, 1u);
  EXPECT_EQ(c.max_cycles_without_control, 5u);
  // Back at once (the next seq): no cycle without a control.
  const auto back = t.onApplied(idOf(1), 107, 3000);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->cycles_without_control, 0u);
  EXPECT_EQ(t.current().takeovers, 2u);
  EXPECT_EQ(t.current().max_cycles_without_control, 5u);
}

TEST(InCommandTracker, KeepsTheNewestTakeoversInOrder) {
  InCommandTracker t;
  t.onApplied(idOf(0), 0, 0);
  const std::size_t n = InCommandTracker::kRecentTakeovers + 3;
  for (std::size_t i = 1; i <= n; ++i) t.onApplied(idOf(static_cast<uint8_t>(i % 2)), i, 0);
  const auto recent = t.recent();
  ASSERT_EQ(recent.size(), InCommandTracker::kRecentTakeovers);
  EXPECT_EQ(recent.front().seq, n - InCommandTracker::kRecentTakeovers + 1);
  EXPECT_EQ(recent.back().seq, n);
  EXPECT_EQ(t.current().takeovers, n);
}

TEST(InCommandTracker, ConcurrentWritersAndReadersAgree) {
  InCommandTracker t;
  std::thread writer_thread([&] {
    for (uint64_t seq = 0; seq < 20000; ++seq) t.onApplied(idOf(seq / 1000 % 2), seq, 0);
  });
  for (int i = 0; i < 1000; ++i) {
    const auto c = t.current();
    EXPECT_LE(c.takeovers, 19u);
  }
  writer_thread.join();
  EXPECT_EQ(t.current().takeovers, 19u);
}

}  // namespace
