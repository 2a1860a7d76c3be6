// common/dds against real Fast DDS participants on the loopback profile.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/common/Locator.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/profile.hpp"
#include "dozer/dds/test_support.hpp"
#include "dozer/dds/signals.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/dds/wait_loop.hpp"
#include "dozer_msgs/msg/HealthPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using dozer::dds::Participant;
using dozer::dds::ParticipantOptions;
using dozer::dds::ProfileError;

const std::string kLoopback = std::string(DOZER_SOURCE_DIR) + "/deploy/fastdds/loopback.xml";

// A domain per test binary run keeps parallel ctest runs apart.
using dozer::dds::testing::test_domain;
using dozer::dds::testing::wait_until;
ParticipantOptions options(const std::string& name) { return dozer::dds::testing::loopback_options(name, kLoopback); }

TEST(Profile, ExpandsVariablesAndNamesTheUnsetOne) {
  auto lookup = [](const char* n) -> const char* {
    return std::string(n) == "DOZER_LOCAL_ADDRESS" ? "10.0.0.1" : nullptr;
  };
  EXPECT_EQ(dozer::dds::expand_variables("<a>${DOZER_LOCAL_ADDRESS}</a>", "f.xml", lookup),
            "<a>10.0.0.1</a>");
  try {
    dozer::dds::expand_variables("<a/>\n<b>${DOZER_PEER_ADDRESS}</b>", "machine.xml", lookup);
    FAIL() << "expected ProfileError";
  } catch (const ProfileError& e) {
    EXPECT_STREQ(e.what(), "machine.xml:2: ${DOZER_PEER_ADDRESS} is not set in the environment");
  }
  EXPECT_THROW(dozer::dds::expand_variables("${OPEN", "f.xml", lookup), ProfileError);
}

TEST(Profile, MissingFileIsAOneLineError) {
  try {
    dozer::dds::resolve_profile_file("/nonexistent/dozer.xml");
    FAIL() << "expected ProfileError";
  } catch (const ProfileError& e) {
    EXPECT_STREQ(e.what(), "Fast DDS profile file '/nonexistent/dozer.xml' does not exist");
  }
}

TEST(Profile, EnvironmentSelectsTheFile) {
  setenv(dozer::dds::kProfileEnv, kLoopback.c_str(), 1);
  EXPECT_EQ(dozer::dds::resolve_profile_file(""), fs::path(kLoopback));
  setenv(dozer::dds::kProfileEnv, "/nonexistent/env.xml", 1);
  EXPECT_THROW(dozer::dds::resolve_profile_file(""), ProfileError);
  unsetenv(dozer::dds::kProfileEnv);
  // Default search finds the in-tree file from the repository root (the tests' working dir).
  EXPECT_EQ(dozer::dds::resolve_profile_file("").filename(), "loopback.xml");
}

TEST(Profile, MalformedXmlIsRejected) {
  const fs::path bad = fs::temp_directory_path() / ("dozer_bad_" + std::to_string(getpid()) + ".xml");
  std::ofstream(bad) << "<dds><profiles><participant profile_name=\"x\">";
  EXPECT_THROW(dozer::dds::load_profiles(bad), ProfileError);
  fs::remove(bad);
}

TEST(Participant, UnknownProfileNameIsAnError) {
  auto o = options("dozer-test");
  o.profile = "no_such_profile";
  try {
    Participant p(o);
    FAIL() << "expected ProfileError";
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown participant profile 'no_such_profile'"),
              std::string::npos)
        << e.what();
  }
}

TEST(Endpoint, UnknownQosProfileIsAnError) {
  Participant p(options("dozer-test"));
  using W = dozer::dds::Writer<dozer_msgs::msg::HealthPubSubType>;
  EXPECT_THROW(W(p, "rt/dozer/health", "no_such_qos"), ProfileError);
}

// Records what the other participant announces.
class DiscoveryRecorder : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) {
      return;
    }
    const std::lock_guard lock(mutex);
    names.push_back(info.info.m_participantName.to_string());
    for (const auto* list : {&info.info.metatraffic_locators, &info.info.default_locators}) {
      for (const auto& l : list->unicast) locators.push_back(l);
      for (const auto& l : list->multicast) locators.push_back(l);
    }
  }
  std::mutex mutex;
  std::vector<std::string> names;
  std::vector<eprosima::fastrtps::rtps::Locator_t> locators;
};

TEST(Participant, AnnouncesOnlyLoopbackAndSharedMemoryLocators) {
  Participant a(options("dozer-a"));
  DiscoveryRecorder recorder;
  a.get().set_listener(&recorder);
  Participant b(options("dozer-b"));
  ASSERT_TRUE(wait_until(
      [&] {
        const std::lock_guard lock(recorder.mutex);
        return !recorder.names.empty();
      },
      5s));
  a.get().set_listener(nullptr);
  const std::lock_guard lock(recorder.mutex);
  EXPECT_EQ(recorder.names.front(), "dozer-b");
  ASSERT_FALSE(recorder.locators.empty());
  for (const auto& l : recorder.locators) {
    if (l.kind == LOCATOR_KIND_SHM) continue;
    ASSERT_EQ(l.kind, LOCATOR_KIND_UDPv4) << l;
    EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::toIPv4string(l), "127.0.0.1") << l;
  }
}

TEST(Endpoint, HealthFlowsBetweenTwoParticipantsThroughAWaitLoop) {
  Participant pub_side(options("dozer-pub"));
  Participant sub_side(options("dozer-sub"));
  dozer::dds::Writer<dozer_msgs::msg::HealthPubSubType> writer(pub_side, "rt/dozer/health", "health");
  dozer::dds::Reader<dozer_msgs::msg::HealthPubSubType> reader(sub_side, "rt/dozer/health", "health");
  ASSERT_TRUE(wait_until([&] { return writer.matched() == 1; }, 5s));

  dozer::dds::WaitLoop loop;
  std::vector<dozer_msgs::msg::Health> got;
  loop.add(reader.condition(eprosima::fastdds::dds::StatusMask::data_available()), [&] {
    dozer_msgs::msg::Health h;
    while (reader.take(h)) got.push_back(h);
    if (got.size() >= 3) loop.stop();
  });
  std::thread publisher([&] {
    for (int i = 0; i < 50 && !loop.stopped(); ++i) {
      dozer_msgs::msg::Health h;
      h.service("dozer-pub");
      h.stamp(dozer::dds::to_msg(1'000'000'000LL * i + 5));
      h.uptime_s(i);
      writer.write(h);
      std::this_thread::sleep_for(20ms);
    }
    loop.stop();
  });
  loop.run();
  publisher.join();
  ASSERT_GE(got.size(), 3u);
  EXPECT_EQ(got[0].service(), "dozer-pub");
  EXPECT_LT(got[0].uptime_s(), got[2].uptime_s());
  EXPECT_EQ(got[0].stamp().nanosec(), 5u);
}

// dozer-control's map mirror feed: its reader of rt/dozer/map/tiles (profile map_tiles, one
// instance per tile) joins after 24 tiles were written, gets all of them and keeps receiving
// the changed tiles. With the default max_instances (10) a reader refuses the 11th tile and,
// reliable, never acknowledges it: nothing after it is delivered (docs/spy.md "Keyed topics").
TEST(Endpoint, LateMapTilesReaderGetsEveryTileAndKeepsReceivingChangedOnes) {
  using dozer_msgs::msg::MapTilePubSubType;
  Participant pub_side(options("dozer-mapping"));
  dozer::dds::Writer<MapTilePubSubType> writer(pub_side, "rt/dozer/map/tiles", "map_tiles");
  constexpr int kTiles = 24;
  std::vector<std::uint64_t> revision(kTiles, 0);
  dozer_msgs::msg::MapTile tile;
  tile.cells_x(64);
  tile.cells_y(64);
  tile.resolution(0.2f);
  tile.data(std::vector<std::uint8_t>(3000, 7));
  auto publish = [&](int k) {
    tile.tile_ix(k % 6);
    tile.tile_iy(k / 6);
    tile.revision(++revision[static_cast<std::size_t>(k)]);
    return writer.write(tile);
  };
  for (int k = 0; k < kTiles; ++k) ASSERT_TRUE(publish(k));

  Participant sub_side(options("dozer-control"));
  dozer::dds::Reader<MapTilePubSubType> reader(sub_side, "rt/dozer/map/tiles", "map_tiles");
  ASSERT_TRUE(wait_until([&] { return writer.matched() == 1; }, 5s));
  std::map<std::pair<int, int>, std::uint64_t> got;  // newest revision per tile (loop thread)
  std::size_t samples = 0;
  std::atomic<bool> published{false};
  dozer::dds::WaitLoop loop;
  loop.add(reader.condition(eprosima::fastdds::dds::StatusMask::data_available()), [&] {
    dozer_msgs::msg::MapTile m;
    while (reader.take(m)) {
      ++samples;
      auto& r = got[{m.tile_ix(), m.tile_iy()}];
      EXPECT_GT(m.revision(), r) << "tile " << m.tile_ix() << "," << m.tile_iy();
      r = m.revision();
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + 15s;
  loop.every(50ms, [&] {
    bool all = published.load() && got.size() == static_cast<std::size_t>(kTiles);
    for (int k = 0; all && k < kTiles; ++k) {
      const std::pair<int, int> key{k % 6, k / 6};
      all = got[key] == revision[static_cast<std::size_t>(k)];
    }
    if (all || std::chrono::steady_clock::now() > deadline) loop.stop();
  });
  std::thread publisher([&] {
    // 40 batches of 4 changed tiles, 50 ms apart: every tile changes 6 or 7 times.
    for (int batch = 0, next = 0; batch < 40; ++batch) {
      for (int i = 0; i < 4; ++i, next = (next + 1) % kTiles) EXPECT_TRUE(publish(next));
      std::this_thread::sleep_for(50ms);
    }
    published = true;
  });
  loop.run();
  publisher.join();
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kTiles));
  for (int k = 0; k < kTiles; ++k) {
    const std::pair<int, int> key{k % 6, k / 6};
    EXPECT_EQ(got[key], revision[static_cast<std::size_t>(k)]) << "tile " << key.first << "," << key.second;
  }
  EXPECT_GT(samples, static_cast<std::size_t>(kTiles) + 80) << "most changes delivered, not only the newest";
}

TEST(WaitLoop, TicksAndStopsFromAnotherThread) {
  dozer::dds::WaitLoop loop;
  std::atomic<int> ticks{0};
  loop.every(10ms, [&] { ++ticks; });
  std::thread stopper([&] {
    wait_until([&] { return ticks.load() >= 5; }, 2s);
    loop.stop();
  });
  loop.run();
  stopper.join();
  EXPECT_GE(ticks.load(), 5);
}

// In a child process: StopSignal must be constructed before any other thread exists (as in a
// service's main), which the test binary's earlier tests would violate. `send` signals the
// child's own process; the child exits 0 when SIGTERM then reached the callback.
void expect_sigterm_reaches_the_callback(const std::function<void()>& send) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::atomic<int> got{0};
    int code = 10;
    {
      dozer::dds::StopSignal stop([&](int sig) { got = sig; });
      send();
      if (wait_until([&] { return got.load() != 0; }, 2s) && stop.received() == SIGTERM) code = 0;
    }
    _exit(got.load() == SIGTERM ? code : 11);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "child died from signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(StopSignal, SigtermReachesTheCallbackThread) {
  expect_sigterm_reaches_the_callback([] { kill(getpid(), SIGTERM); });
}

TEST(StopSignal, ASigusr2FromOutsideDoesNotEndTheWaiter) {
  // SIGUSR2 is how the destructor wakes the waiter; one sent by anybody else must not end it,
  // or a later SIGTERM would go unheard (blocked in every thread) until systemd's SIGKILL.
  expect_sigterm_reaches_the_callback([] {
    kill(getpid(), SIGUSR2);
    std::this_thread::sleep_for(50ms);
    kill(getpid(), SIGTERM);
  });
}

TEST(WaitLoop, ClearDropsTheHandlersAndWhatTheyCaptured) {
  // A service's conditions and handlers belong to objects destroyed after the loop ends: the
  // shell clears the loop first, so nothing is left pointing at them.
  auto owner = std::make_shared<int>(7);
  dozer::dds::WaitLoop loop;
  {
    auto guard = std::make_unique<eprosima::fastdds::dds::GuardCondition>();
    loop.add(*guard, [owner] { (void)*owner; });
    loop.every(10ms, [owner] { (void)*owner; });
    EXPECT_EQ(owner.use_count(), 3);
    loop.clear();
    EXPECT_EQ(owner.use_count(), 1);
  }  // the condition dies after clear(): the loop's destructor must not touch it
}

// Two test processes running at once must not share a DDS domain (a CutFill test on a fixed
// domain read the writes of its sibling, which ctest ran beside it). A domain this process holds
// is not handed out again, to this process or to another one, until its holder ends.
TEST(TestDomain, AHeldDomainIsNotClaimedAgainHereOrInAnotherProcess) {
  const int mine = test_domain();
  EXPECT_GE(mine, 100);
  EXPECT_LE(mine, 199);
  EXPECT_EQ(test_domain(), mine) << "the same on every call";
  const int second = dozer::dds::testing::claim_test_domain();
  EXPECT_NE(second, mine);
  int pipe_fd[2];
  ASSERT_EQ(pipe(pipe_fd), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int theirs = dozer::dds::testing::claim_test_domain();
    const ssize_t n = write(pipe_fd[1], &theirs, sizeof theirs);
    _exit(n == static_cast<ssize_t>(sizeof theirs) ? 0 : 1);
  }
  int theirs = 0;
  ASSERT_EQ(read(pipe_fd[0], &theirs, sizeof theirs), static_cast<ssize_t>(sizeof theirs));
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  close(pipe_fd[0]);
  close(pipe_fd[1]);
  EXPECT_NE(theirs, mine);
  EXPECT_NE(theirs, second);
  // The child has ended, so its domain is free again: claiming it from here succeeds.
  EXPECT_EQ(dozer::dds::testing::claim_test_domain(theirs), theirs)
      << "domain " << theirs << " stayed held after its process ended";
  EXPECT_NE(dozer::dds::testing::claim_test_domain(mine), mine) << "still held by this process";
}

TEST(Time, ConvertsBothWays) {
  const int64_t ns = 1'765'000'000'123'456'789LL;
  EXPECT_EQ(dozer::dds::to_ns(dozer::dds::to_msg(ns)), ns);
  const auto neg = dozer::dds::to_msg(-1);
  EXPECT_EQ(neg.sec(), -1);
  EXPECT_EQ(neg.nanosec(), 999'999'999u);
}

}  // namespace
