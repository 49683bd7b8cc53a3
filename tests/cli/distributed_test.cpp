// Distributed meta-training (c10d Gloo on loopback): W workers give one worker's θ, resume works
// for the group, and a dead or hung worker stops the others with an error instead of a hang.
#include <ATen/ATen.h>
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>

#include <filesystem>

#include "cli/cli_fixture.h"
#include "pointmaml/meta/collective.h"
#include "pointmaml/meta/maml.h"
#include "pointmaml/meta/run_log.h"
#include "pointmaml/meta/side_by_side.h"
#include "pointmaml/model/checkpoint.h"

namespace fs = std::filesystem;
using namespace pointmaml;
using namespace pointmaml::testing;

namespace {

// Dropout on, validation on, 4 tasks per meta-step: everything the split could perturb.
std::string train_args(const std::string& out, int steps = 4) {
  return "meta-train --blocks blocks/Area_1.h5 blocks/Area_2.h5 --config " + kTiny + " --meta-batch 4 --dropout 0.3" +
         " --steps-per-epoch " + std::to_string(steps) + " --out " + out;
}

class Distributed : public ::testing::Test {
 protected:
  void SetUp() override {
    if (distributed_backends().empty()) GTEST_SKIP() << "built without c10d Gloo";
  }
};

// Rank 0 and rank 1 started by hand on one file rendezvous; returns their pids.
std::pair<pid_t, pid_t> start_pair(const std::string& out, const std::string& store, double timeout_s) {
  fs::remove(path(store));
  const std::string common = train_args(out, 2000) + " --world-size 2 --rendezvous file:" + store + " --dist-timeout " +
                             std::to_string(timeout_s);
  return {start("-q --threads 1 " + common + " --rank 0", out + ".rank0.txt"),
          start("-q --threads 1 " + common + " --rank 1", "/dev/null")};
}

}  // namespace

TEST_F(Distributed, TwoWorkersGiveTheThetaOfOneWorker) {
  std::string out;
  ASSERT_EQ(sh("--threads 1 " + train_args("dist_one"), &out), 0) << out;
  ASSERT_EQ(sh("launch -n 2 --threads-per-worker 1 -- " + train_args("dist_two"), &out), 0) << out;
  const Checkpoint one = load_checkpoint(path("dist_one/last.ckpt"));
  const Checkpoint two = load_checkpoint(path("dist_two/last.ckpt"));
  EXPECT_EQ(one.state.at("step"), 4);
  EXPECT_EQ(two.state.at("step"), 4);
  const Params init = init_pointnet(one.arch, 0);
  EXPECT_GT(max_abs_diff(one.params(), init), 1e-3) << "the run must actually move θ";
  EXPECT_EQ(max_abs_diff(one.params(), two.params()), 0.0);  // bit for bit, as the README says (same threads)
  // The same losses were logged (by worker 0 alone: one line per step plus the validation).
  const auto log1 = RunLog::read(path("dist_one/log.jsonl")), log2 = RunLog::read(path("dist_two/log.jsonl"));
  ASSERT_EQ(log1.size(), log2.size());
  for (size_t i = 0; i < log1.size(); ++i) {
    if (log1[i].contains("query_loss")) EXPECT_NEAR(log1[i]["query_loss"], log2[i]["query_loss"], 1e-5);
    if (log1[i].contains("val_miou")) EXPECT_NEAR(log1[i]["val_miou"], log2[i]["val_miou"], 1e-6);
  }
}

// One worker with 2 threads runs its 4 tasks side by side, one thread each (meta/maml.h): the θ
// of the same run on one thread, in turn, bit for bit.
TEST(MetaTrainSideBySide, TwoThreadsGiveTheThetaOfOneThread) {
  if (!tasks_side_by_side_built()) GTEST_SKIP() << "built without libgomp: the tasks run in turn";
  std::string out;
  ASSERT_EQ(sh("--threads 1 " + train_args("side_one"), &out), 0) << out;
  ASSERT_EQ(sh("--threads 2 " + train_args("side_two"), &out), 0) << out;
  const Checkpoint one = load_checkpoint(path("side_one/last.ckpt"));
  const Checkpoint two = load_checkpoint(path("side_two/last.ckpt"));
  EXPECT_GT(max_abs_diff(one.params(), init_pointnet(one.arch, 0)), 1e-3) << "the run must actually move θ";
  EXPECT_EQ(max_abs_diff(one.params(), two.params()), 0.0);
}

TEST_F(Distributed, KilledGroupResumesToTheSameTheta) {
  std::string out;
  ASSERT_EQ(sh("--threads 1 " + train_args("dist_ref", 6), &out), 0) << out;
  // SIGKILL the launcher and both workers as soon as a checkpoint exists, then launch again.
  fs::remove_all(path("dist_killed"));
  run_until_checkpoint_then_kill("launch -n 2 --threads-per-worker 1 -- " + train_args("dist_killed", 6),
                                 path("dist_killed/last.ckpt"));
  const Checkpoint mid = load_checkpoint(path("dist_killed/last.ckpt"));  // never corrupt
  EXPECT_LT(mid.state.at("step").get<int>(), 6);
  ASSERT_EQ(sh("launch -n 2 --threads-per-worker 1 -- " + train_args("dist_killed", 6), &out), 0) << out;
  const Checkpoint done = load_checkpoint(path("dist_killed/last.ckpt"));
  EXPECT_EQ(done.state.at("step"), 6);
  EXPECT_LT(max_abs_diff(done.params(), load_checkpoint(path("dist_ref/last.ckpt")).params()), 1e-5);
}

TEST_F(Distributed, ADeadWorkerStopsTheOtherWithAClearError) {
  const auto [r0, r1] = start_pair("dist_dead", "dist_dead.store", 60);
  ASSERT_TRUE(wait_for_file(path("dist_dead/last.ckpt")));
  kill_group(r1);
  const int status = wait_for_exit(r0, 30);  // far below --dist-timeout: a closed socket is seen at once
  if (status == -1) kill_group(r0);
  ASSERT_NE(status, -1) << "worker 0 hung after worker 1 died";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_NE(read_file(path("dist_dead.rank0.txt")).find("another worker died or hung"), std::string::npos)
      << read_file(path("dist_dead.rank0.txt"));
  EXPECT_NO_THROW(load_checkpoint(path("dist_dead/last.ckpt")));
}

TEST_F(Distributed, AHungWorkerStopsTheOtherWithinTheTimeout) {
  const auto [r0, r1] = start_pair("dist_hung", "dist_hung.store", 3);
  ASSERT_TRUE(wait_for_file(path("dist_hung/last.ckpt")));
  kill(-r1, SIGSTOP);
  const int status = wait_for_exit(r0, 60);
  kill_group(r1);
  if (status == -1) kill_group(r0);
  ASSERT_NE(status, -1) << "worker 0 hung with worker 1 stopped";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_NE(read_file(path("dist_hung.rank0.txt")).find("--dist-timeout"), std::string::npos)
      << read_file(path("dist_hung.rank0.txt"));
  EXPECT_NO_THROW(load_checkpoint(path("dist_hung/last.ckpt")));
}

TEST_F(Distributed, TcpRendezvousOnLoopbackGivesTheSameTheta) {
  // A free port: bind to port 0, read it, release it.
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  socklen_t len = sizeof(addr);
  ASSERT_EQ(getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const int port = ntohs(addr.sin_port);
  close(fd);
  std::string out;
  ASSERT_EQ(sh("--threads 1 " + train_args("tcp_one", 3), &out), 0) << out;
  const std::string rdzv = " --world-size 2 --dist-timeout 60 --rendezvous tcp://127.0.0.1:" + std::to_string(port);
  const pid_t r0 = start("-q --threads 1 " + train_args("tcp_two", 3) + rdzv + " --rank 0", "tcp.rank0.txt");
  const pid_t r1 = start("-q --threads 1 " + train_args("tcp_two", 3) + rdzv + " --rank 1", "tcp.rank1.txt");
  const int s0 = wait_for_exit(r0, 120), s1 = wait_for_exit(r1, 120);
  if (s0 == -1) kill_group(r0);
  if (s1 == -1) kill_group(r1);
  ASSERT_TRUE(s0 != -1 && WIFEXITED(s0) && WEXITSTATUS(s0) == 0) << read_file(path("tcp.rank0.txt"));
  ASSERT_TRUE(s1 != -1 && WIFEXITED(s1) && WEXITSTATUS(s1) == 0) << read_file(path("tcp.rank1.txt"));
  EXPECT_LT(max_abs_diff(load_checkpoint(path("tcp_one/last.ckpt")).params(),
                         load_checkpoint(path("tcp_two/last.ckpt")).params()),
            1e-6);
}

TEST_F(Distributed, BadGroupOptionsAreRefusedBeforeAnyWork) {
  std::string out;
  EXPECT_NE(sh(train_args("dist_bad") + " --world-size 2 --rank 0 --rendezvous nowhere", &out), 0);
  EXPECT_NE(out.find("expected --rendezvous file:PATH or tcp://HOST:PORT"), std::string::npos) << out;
  EXPECT_NE(sh(train_args("dist_bad") + " --world-size 2 --rank 2 --rendezvous file:x", &out), 0);
  EXPECT_NE(out.find("expected 0 <= --rank < --world-size"), std::string::npos) << out;
  EXPECT_NE(sh("launch -n 8 -- " + train_args("dist_bad"), &out), 0);
  EXPECT_NE(out.find("at most as many workers"), std::string::npos) << out;
  EXPECT_NE(sh("launch -n 2 -- train --out x", &out), 0);
  EXPECT_NE(out.find("expected the command to start"), std::string::npos) << out;
  ASSERT_EQ(sh("--version", &out), 0);
  EXPECT_NE(out.find("distributed c10d gloo"), std::string::npos) << out;
}
