// dozer-spy metrics: the Prometheus text of a Health table, and the HTTP server on loopback.
#include "dozer/spy/metrics.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <string>
#include <thread>

namespace dozer::spy {
namespace {

using Clock = HealthTable::Clock;
using std::chrono::milliseconds;

dozer_msgs::msg::Health health(const std::string& service, const std::string& host) {
  dozer_msgs::msg::Health h;
  h.service(service);
  h.host(host);
  h.pid(42);
  h.state(1);
  h.uptime_s(12.5);
  h.faults().push_back("stale nominal path");
  dozer_msgs::msg::Counter c;
  c.name("tiles_rejected");
  c.value(7);
  h.counters().push_back(c);
  c.name("can-frames.bad");  // not a metric name as it stands
  c.value(3);
  h.counters().push_back(c);
  dozer_msgs::msg::Gauge g;
  g.name("loop_jitter_p99_us");
  g.value(11.25);
  h.gauges().push_back(g);
  return h;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(Metrics, NamesAreSanitizedAndLabelsEscaped) {
  EXPECT_EQ(metric_name("tiles_rejected"), "tiles_rejected");
  EXPECT_EQ(metric_name("can-frames.bad"), "can_frames_bad");
  EXPECT_EQ(metric_name("9lives"), "_9lives");
  EXPECT_EQ(metric_name(""), "_");
  EXPECT_EQ(label_value("a\"b\\c\nd"), "a\\\"b\\\\c\\nd");
}

TEST(Metrics, EachServiceIsOneLabelSetAndEachFamilyHasOneTypeLine) {
  HealthTable t;
  const auto t0 = Clock::now();
  t.update(health("dozer-control", "rtbox"), t0);
  t.update(health("dozer-mapping", "jetson"), t0);
  const std::string text = t.prometheus(t0 + milliseconds(500));
  EXPECT_NE(text.find("dozer_tiles_rejected_total{service=\"dozer-control\",host=\"rtbox\"} 7\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dozer_can_frames_bad_total{service=\"dozer-mapping\",host=\"jetson\"} 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dozer_loop_jitter_p99_us{service=\"dozer-control\",host=\"rtbox\"} 11.25\n"), std::string::npos) << text;
  EXPECT_NE(text.find("dozer_state{service=\"dozer-control\",host=\"rtbox\"} 1\n"), std::string::npos);
  EXPECT_NE(text.find("dozer_faults{service=\"dozer-control\",host=\"rtbox\"} 1\n"), std::string::npos);
  EXPECT_NE(text.find("dozer_up{service=\"dozer-mapping\",host=\"jetson\"} 1\n"), std::string::npos);
  EXPECT_NE(text.find("dozer_health_age_seconds{service=\"dozer-mapping\",host=\"jetson\"} 0.5\n"), std::string::npos) << text;
  EXPECT_EQ(count(text, "# TYPE dozer_tiles_rejected_total counter\n"), 1U);
  EXPECT_EQ(count(text, "# TYPE dozer_up gauge\n"), 1U);
  EXPECT_NE(text.find("dozer_spy_health_samples_total 2\n"), std::string::npos);
  // A family's samples follow its TYPE line without another family in between.
  const auto type = text.find("# TYPE dozer_up gauge\n");
  const auto a = text.find("dozer_up{service=\"dozer-control\"");
  const auto b = text.find("dozer_up{service=\"dozer-mapping\"");
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(text.find("# TYPE", type + 1) > std::max(a, b), true) << text;
}

TEST(Metrics, ASilentServiceIsDownThenForgotten) {
  HealthTable t(milliseconds(2000), milliseconds(10000));
  const auto t0 = Clock::now();
  t.update(health("dozer-control", "rtbox"), t0);
  EXPECT_NE(t.prometheus(t0 + milliseconds(3000)).find("dozer_up{service=\"dozer-control\",host=\"rtbox\"} 0\n"),
            std::string::npos);
  const std::string later = t.prometheus(t0 + milliseconds(11000));
  EXPECT_EQ(later.find("dozer-control"), std::string::npos) << later;
  EXPECT_EQ(t.services(), 0U);
}

TEST(Metrics, TheTableIsBoundedAndCountsWhatItDrops) {
  HealthTable t;
  const auto t0 = Clock::now();
  for (std::size_t i = 0; i < HealthTable::kMaxServices + 5; ++i) {
    t.update(health("svc" + std::to_string(i), "h"), t0);
  }
  EXPECT_EQ(t.services(), HealthTable::kMaxServices);
  EXPECT_NE(t.prometheus(t0).find("dozer_spy_services_dropped_total 5\n"), std::string::npos);
}

// One request over loopback TCP; the whole response.
std::string request(int port, const std::string& text) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return "connect failed";
  }
  ::send(fd, text.data(), text.size(), MSG_NOSIGNAL);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  return out;
}

TEST(Metrics, HttpServesMetricsAndRefusesTheRest) {
  MetricsHttp http("127.0.0.1", 0);
  ASSERT_GT(http.port(), 0);
  std::string got[4];
  std::thread client([&] {
    got[0] = request(http.port(), "GET /metrics HTTP/1.1\r\nHost: x\r\n\r\n");
    got[1] = request(http.port(), "GET /nothing HTTP/1.1\r\n\r\n");
    got[2] = request(http.port(), "POST /metrics HTTP/1.1\r\n\r\n");
    got[3] = request(http.port(), "GET /metrics?x=1 HTTP/1.0\r\n\r\n");
  });
  int served = 0;
  for (int i = 0; i < 200 && served < 4; ++i) {
    if (http.serve_once(milliseconds(50), [] { return std::string("dozer_up 1\n"); })) ++served;
  }
  client.join();
  EXPECT_EQ(served, 4);
  EXPECT_EQ(got[0].rfind("HTTP/1.1 200 OK\r\n", 0), 0U) << got[0];
  EXPECT_NE(got[0].find("Content-Type: text/plain; version=0.0.4"), std::string::npos);
  EXPECT_NE(got[0].find("\r\n\r\ndozer_up 1\n"), std::string::npos) << got[0];
  EXPECT_EQ(got[1].rfind("HTTP/1.1 404", 0), 0U) << got[1];
  EXPECT_EQ(got[2].rfind("HTTP/1.1 405", 0), 0U) << got[2];
  EXPECT_EQ(got[3].rfind("HTTP/1.1 200 OK\r\n", 0), 0U) << got[3];
}

TEST(Metrics, AnAddressThatIsNotIpv4IsAClearError) {
  try {
    MetricsHttp http("localhost", 9464);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("localhost:9464"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dozer::spy
