// A cached training run is reused only when the whole config that trained it is the one asked for:
// the same experiment again reuses it; a changed key trains anew, says which key, and keeps the old
// run aside (nothing written before is lost).
#include <gtest/gtest.h>

#include <filesystem>

#include "cli/cli_fixture.h"

using namespace pointmaml::testing;
namespace fs = std::filesystem;

TEST(Cache, AStaleCachedRunIsSetAsideAndTrainedAgain) {
  const std::string base =
      "experiment methods --data blocks --out cache_exp --runs cache_runs --methods maml --config " + kTiny +
      " --test-episodes 1";
  std::string out;
  ASSERT_EQ(sh(base, &out), 0) << out;
  const std::string ckpt = path("cache_runs/maml_A12345_2w1s/best.ckpt");
  ASSERT_TRUE(fs::exists(ckpt));
  const auto trained = fs::last_write_time(ckpt);
  ASSERT_EQ(sh(base, &out), 0) << out;
  EXPECT_EQ(fs::last_write_time(ckpt), trained) << "the same config must reuse the run";
  EXPECT_EQ(out.find("trained with another config"), std::string::npos) << out;
  ASSERT_EQ(sh(base + " --meta-lr 0.002", &out), 0) << out;
  EXPECT_NE(out.find("trained with another config (meta_train.meta_lr)"), std::string::npos) << out;
  int aside = 0;
  for (const auto& e : fs::directory_iterator(path("cache_runs")))
    aside += e.path().filename().string().find(".stale-1") != std::string::npos;
  EXPECT_EQ(aside, 1);
}
