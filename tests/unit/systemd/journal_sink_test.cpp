// The journald sink as journald would read it: a stand-in of the native socket
// (tests/integration/support/journal_stand_in.hpp) receives what an spdlog logger with the
// sink sends, and the test finds PRIORITY (syslog levels), SYSLOG_IDENTIFIER, SENSOR_ID,
// MESSAGE, CODE_* and a multi-line message in the binary-safe form.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <memory>
#include <string>

#include "adapters/systemd/journal_sink.hpp"
#include "tests/integration/support/journal_stand_in.hpp"

namespace startrack::systemd {
namespace {

using testing::JournalStandIn;

std::filesystem::path socket_path(const char* name) {
  return std::filesystem::temp_directory_path() /
         (std::string("startrack-journal-") + name + "-" + std::to_string(getpid()) + ".sock");
}

TEST(JournalSink, WarningAndErrorCarryTheirSyslogPriorityAndTheSensorId) {
  JournalStandIn journal(socket_path("levels"));
  auto sink = std::make_shared<JournalSink>("startrackd-test", journal.path());
  ASSERT_TRUE(sink->reachable());
  sink->set_sensor_id("mast-port");
  spdlog::logger logger("test", sink);
  logger.set_level(spdlog::level::trace);

  logger.warn("camera lost for {} s", 3);
  logger.error("calibration {} refused", "cal-0123456789abcdef");
  logger.info("started");
  logger.debug("frame 7");

  const auto warning = journal.receive();
  ASSERT_TRUE(warning.has_value());
  EXPECT_EQ(warning->field("PRIORITY"), "4");  // LOG_WARNING: journalctl -p warning shows it
  EXPECT_EQ(warning->field("SENSOR_ID"), "mast-port");
  EXPECT_EQ(warning->field("SYSLOG_IDENTIFIER"), "startrackd-test");
  EXPECT_EQ(warning->field("MESSAGE"), "camera lost for 3 s");
  EXPECT_FALSE(warning->binary.at("MESSAGE"));

  const auto error = journal.receive();
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->field("PRIORITY"), "3");  // LOG_ERR
  EXPECT_EQ(error->field("SENSOR_ID"), "mast-port");
  EXPECT_EQ(error->field("MESSAGE"), "calibration cal-0123456789abcdef refused");

  const auto info = journal.receive();
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->field("PRIORITY"), "6");  // LOG_INFO: not shown by -p warning
  const auto debug = journal.receive();
  ASSERT_TRUE(debug.has_value());
  EXPECT_EQ(debug->field("PRIORITY"), "7");
  EXPECT_FALSE(journal.receive(200).has_value()) << "each message is sent once";
}

TEST(JournalSink, AMessageWithANewlineIsSentBinarySafe) {
  JournalStandIn journal(socket_path("newline"));
  auto sink = std::make_shared<JournalSink>("startrackd-test", journal.path());
  spdlog::logger logger("test", sink);
  const std::string text = "line one\nline two=with an equals sign\n\nlast";
  logger.error("{}", text);
  const auto entry = journal.receive();
  ASSERT_TRUE(entry.has_value());
  EXPECT_TRUE(entry->binary.at("MESSAGE"));
  EXPECT_EQ(entry->field("MESSAGE"), text);
  EXPECT_EQ(entry->field("PRIORITY"), "3");
  EXPECT_EQ(entry->fields.count("SENSOR_ID"), 0u) << "no sensor id set: the field is left out";
}

TEST(JournalSink, TheCallSiteGoesIntoCodeFields) {
  JournalStandIn journal(socket_path("code"));
  auto sink = std::make_shared<JournalSink>("startrackd-test", journal.path());
  spdlog::logger logger("test", sink);
  const int line = __LINE__ + 1;
  logger.log(spdlog::source_loc{"daemon/x.cpp", line, "f"}, spdlog::level::warn, "here");
  const auto entry = journal.receive();
  ASSERT_TRUE(entry.has_value());
  EXPECT_EQ(entry->field("CODE_FILE"), "daemon/x.cpp");
  EXPECT_EQ(entry->field("CODE_LINE"), std::to_string(line));
  EXPECT_EQ(entry->field("CODE_FUNC"), "f");
}

TEST(JournalSink, NoJournalListeningIsSeenBeforeUse) {
  const auto path = socket_path("absent");
  std::filesystem::remove(path);
  JournalSink sink("startrackd-test", path);
  EXPECT_FALSE(sink.reachable());
}

TEST(JournalSink, SyslogPriorities) {
  EXPECT_EQ(syslog_priority(spdlog::level::trace), 7);
  EXPECT_EQ(syslog_priority(spdlog::level::info), 6);
  EXPECT_EQ(syslog_priority(spdlog::level::warn), 4);
  EXPECT_EQ(syslog_priority(spdlog::level::err), 3);
  EXPECT_EQ(syslog_priority(spdlog::level::critical), 2);
}

}  // namespace
}  // namespace startrack::systemd
