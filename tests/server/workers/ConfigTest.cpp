#include "server/workers/Config.h"

#include "tests/support/TestSupport.h"

#include <gtest/gtest.h>

namespace towerscan::server {
namespace {

TEST(ConfigTest, FlagsWinOverEnvironmentOverFile) {
  const Settings file = {{"port", "7000"}, {"workers", "3"}, {"data_dir", "/file"}};
  const Settings env = {{"port", "7001"}, {"workers", "4"}};
  const Settings flags = {{"port", "7002"}};
  const ServeConfig config = resolveConfig(file, env, flags, 8);
  EXPECT_EQ(config.port, 7002);
  EXPECT_EQ(config.workers, 4);
  EXPECT_EQ(config.data_dir, "/file");
  EXPECT_EQ(config.threads_per_job, 2);
}

TEST(ConfigTest, DefaultsUseOneWorkerPerTwoCores) {
  const ServeConfig config = resolveConfig({}, {}, {}, 8);
  EXPECT_EQ(config.workers, 4);
  EXPECT_EQ(config.port, 8080);
  EXPECT_EQ(config.bind, "127.0.0.1");
  EXPECT_EQ(config.max_upload_bytes, std::uint64_t{8} << 30);
  EXPECT_EQ(resolveConfig({}, {}, {}, 1).workers, 1);
}

TEST(ConfigTest, NoWorkersMakesAnApiNodeOnPostgresOnly) {
  const Settings postgres = {{"database_url", "postgresql://db/towerscan"}, {"workers", "0"}};
  const ServeConfig api = resolveConfig({}, {}, postgres, 8);
  EXPECT_EQ(api.workers, 0);
  EXPECT_EQ(api.threads_per_job, 8);
  try {
    (void)resolveConfig({}, {}, {{"workers", "0"}}, 8);
    FAIL() << "an API node on SQLite, whose jobs nothing could run";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("database_url"), std::string::npos) << e.what();
  }
}

TEST(ConfigTest, JobLeasesAndAttemptsAreSettableAndChecked) {
  const ServeConfig defaults = resolveConfig({}, {}, {}, 2);
  EXPECT_EQ(defaults.job_lease_s, 30);
  EXPECT_EQ(defaults.job_attempts, 3);
  const ServeConfig set = resolveConfig({{"job_attempts", "5"}}, {{"job_lease_s", "4"}}, {}, 2);
  EXPECT_EQ(set.job_lease_s, 4);
  EXPECT_EQ(set.job_attempts, 5);
  EXPECT_THROW((void)resolveConfig({}, {}, {{"job_lease_s", "1"}}, 2), ConfigError);
  EXPECT_THROW((void)resolveConfig({}, {}, {{"job_attempts", "0"}}, 2), ConfigError);
}

TEST(ConfigTest, WideBindNeedsAToken) {
  EXPECT_THROW((void)resolveConfig({}, {}, {{"bind", "0.0.0.0"}}, 2), ConfigError);
  const ServeConfig config = resolveConfig({}, {{"token", "abc"}}, {{"bind", "0.0.0.0"}}, 2);
  EXPECT_EQ(config.token, "abc");
  EXPECT_TRUE(isLoopback("127.0.0.1"));
  EXPECT_TRUE(isLoopback("::1"));
  EXPECT_FALSE(isLoopback("192.168.1.5"));
}

TEST(ConfigTest, TokenFileIsReadAndTrimmed) {
  testing::TempDir dir;
  testing::writeFile(dir / "token", "  t0ken\n");
  const ServeConfig config = resolveConfig({}, {}, {{"token_file", (dir / "token").string()}}, 2);
  EXPECT_EQ(config.token, "t0ken");
  testing::writeFile(dir / "empty", "\n");
  EXPECT_THROW((void)resolveConfig({}, {}, {{"token_file", (dir / "empty").string()}}, 2),
               ConfigError);
}

TEST(ConfigTest, BadValuesNameTheirKey) {
  try {
    (void)resolveConfig({}, {{"port", "80x"}}, {}, 2);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("port"), std::string::npos);
  }
  EXPECT_THROW((void)resolveConfig({}, {}, {{"workers", "-1"}}, 2), ConfigError);
  EXPECT_THROW((void)resolveConfig({}, {}, {{"log_format", "xml"}}, 2), ConfigError);
}

TEST(ConfigTest, AnalysisParamsAreSplitAndCheckedAtStart) {
  const ServeConfig config = resolveConfig(
      {{"analysis_params", "faces.face_tolerance_mm=0.5; denoising.ground.enabled=false"}}, {},
      {{"seed", "7"}}, 2);
  EXPECT_EQ(config.analysis_params, (std::vector<std::string>{"faces.face_tolerance_mm=0.5",
                                                              "denoising.ground.enabled=false"}));
  EXPECT_EQ(config.seed, 7u);
  EXPECT_TRUE(resolveConfig({}, {}, {}, 2).analysis_params.empty());
  try {
    (void)resolveConfig({}, {}, {{"analysis_params", "faces.face_tolerance=0.5"}}, 2);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("analysis_params"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("faces.face_tolerance"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)resolveConfig({}, {}, {{"analysis_params", "faces.face_tolerance_mm"}}, 2),
               ConfigError);
  EXPECT_THROW((void)resolveConfig({}, {}, {{"seed", "-3"}}, 2), ConfigError);
}

TEST(ConfigTest, ErectionDefaultsAreSettableAndChecked) {
  const ServeConfig defaults = resolveConfig({}, {}, {}, 2);
  EXPECT_EQ(defaults.erection_verticality_ratio, 4000.0);
  EXPECT_FALSE(defaults.erection_verticality_mm.has_value());
  const ServeConfig config =
      resolveConfig({{"erection_verticality_mm", "60"}}, {{"erection_min_contact_ratio", "0.7"}},
                    {{"erection_max_shim_mm", "4.5"}}, 2);
  EXPECT_EQ(config.erection_verticality_mm, 60.0);
  EXPECT_EQ(config.erection_min_contact_ratio, 0.7);
  EXPECT_EQ(config.erection_max_shim_mm, 4.5);
  for (const auto& [key, bad] :
       {std::pair{"erection_min_contact_ratio", "1.5"},
        std::pair{"erection_verticality_ratio", "0"}, std::pair{"erection_corner_step_mm", "x"}}) {
    try {
      (void)resolveConfig({}, {}, {{key, bad}}, 2);
      ADD_FAILURE() << key << " = " << bad << " was taken";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

TEST(ConfigTest, WebhooksNeedASecretAndTakeTheirBounds) {
  const ServeConfig off = resolveConfig({}, {}, {}, 2);
  EXPECT_TRUE(off.webhook_allow.empty());
  try {
    (void)resolveConfig({{"webhook_allow", "hooks.example"}}, {}, {}, 2);
    ADD_FAILURE() << "webhooks without a secret were accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("webhook_secret"), std::string::npos) << e.what();
  }
  const ServeConfig on =
      resolveConfig({{"webhook_allow", "hooks.example, 127.0.0.1:9000 https://ci.example/t/"},
                     {"webhook_backoff_s", "0.5"},
                     {"webhook_max_attempts", "3"}},
                    {{"webhook_secret", "sixteen-chars-ok"}}, {}, 2);
  EXPECT_EQ(on.webhook_allow,
            (std::vector<std::string>{"hooks.example", "127.0.0.1:9000", "https://ci.example/t/"}));
  EXPECT_EQ(on.webhook_secret, "sixteen-chars-ok");
  EXPECT_DOUBLE_EQ(on.webhook_backoff_s, 0.5);
  EXPECT_EQ(on.webhook_max_attempts, 3);
  EXPECT_THROW((void)resolveConfig({{"webhook_max_attempts", "0"}}, {}, {}, 2), ConfigError);
}

TEST(ConfigTest, FilesAreKeyValueLinesOrJson) {
  testing::TempDir dir;
  testing::writeFile(dir / "a.conf", "# site laptop\nport = 9000\ndata-dir = \"/srv/ts\"\n\n");
  const Settings lines = readConfigFile(dir / "a.conf");
  EXPECT_EQ(lines.at("port"), "9000");
  EXPECT_EQ(lines.at("data_dir"), "/srv/ts");
  testing::writeFile(dir / "b.json", R"({"port": 9001, "log_format": "json"})");
  const Settings json = readConfigFile(dir / "b.json");
  EXPECT_EQ(json.at("port"), "9001");
  EXPECT_EQ(json.at("log_format"), "json");
  testing::writeFile(dir / "c.conf", "colour = blue\n");
  EXPECT_THROW((void)readConfigFile(dir / "c.conf"), ConfigError);
}

}  // namespace
}  // namespace towerscan::server
