// Every flag a command accepts reaches the options it runs with: the preset commands (train,
// meta-train, experiment, lr-sweep) are run once with each of their preset flags set away from
// its default, and the config the run recorded must hold every value; a flag for a part of the
// preset the command does not read is refused; a preset key that does not exist is refused; and
// every other command's flags set fields that the command reads.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "cli/cli_fixture.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/core/config.h"

using namespace pointmaml;
using namespace pointmaml::testing;

namespace {

// A preset flag: the value the test gives it and where the preset keeps it.
struct PresetFlag {
  std::string value;  // empty: a switch
  std::string path;   // in the preset JSON
  Json expected;
};

// Values away from both the options' defaults and tiny-test.json, valid together.
const std::map<std::string, PresetFlag>& preset_flags() {
  static const std::map<std::string, PresetFlag> flags = {
      {"--width", {"0.125", "arch.width", 0.125}},
      {"--dropout", {"0.2", "arch.dropout", 0.2}},
      {"--norm", {"layer", "arch.norm", "layer"}},
      {"--tnet", {"", "arch.tnet", true}},
      {"--epochs", {"2", "meta_train.epochs", 2}},
      {"--steps-per-epoch", {"1", "meta_train.steps_per_epoch", 1}},
      {"--meta-batch", {"2", "meta_train.meta_batch", 2}},
      {"--meta-lr", {"0.004", "meta_train.meta_lr", 0.004}},
      {"--cosine", {"", "meta_train.cosine", true}},
      {"--n-way", {"1", "meta_train.n_way", 1}},
      {"--k-shot", {"2", "meta_train.k_shot", 2}},
      {"--t-query", {"2", "meta_train.t_query", 2}},
      {"--inner-steps", {"2", "meta_train.maml.inner_steps", 2}},
      {"--inner-lr", {"0.03", "meta_train.maml.inner_lr", 0.03}},
      {"--first-order", {"", "meta_train.maml.first_order", true}},
      {"--second-order-steps", {"1", "meta_train.maml.second_order_steps", 1}},
      {"--first-order-epochs", {"1", "meta_train.maml.first_order_epochs", 1}},
      {"--multi-step-loss", {"", "meta_train.maml.multi_step_loss", true}},
      {"--lslr", {"", "meta_train.maml.learn_inner_lr", true}},
      {"--anil", {"", "meta_train.maml.anil", true}},
      {"--clip-grad", {"3", "meta_train.maml.clip_grad", 3.0}},
      {"--bf16", {"", "meta_train.maml.bf16", true}},
      {"--no-side-by-side", {"", "meta_train.maml.side_by_side", false}},
      {"--val-episodes", {"1", "meta_train.val_episodes", 1}},
      {"--checkpoint-every", {"7", "meta_train.checkpoint_every", 7}},
      {"--train-epochs", {"2", "train.epochs", 2}},
      {"--train-batch", {"3", "train.batch", 3}},
      {"--train-lr", {"0.002", "train.lr", 0.002}},
      {"--train-steps-per-epoch", {"1", "train.steps_per_epoch", 1}},
      {"--train-decay-epochs", {"3", "train.decay_epochs", 3}},
      {"--train-checkpoint-every", {"9", "train.checkpoint_every", 9}},
      {"--test-episodes", {"1", "eval.test_episodes", 1}},
      {"--episodes-per-combination", {"1", "eval.episodes_per_combination", 1}},
      {"--eval-steps", {"3", "eval.maml.steps", 3}},
      {"--eval-lr", {"0.05", "eval.maml.lr", 0.05}},
      {"--seed", {"5", "seed", 5}},
      {"--device", {"cpu", "device", "cpu"}},
  };
  return flags;
}

// `train` alone spells its supervised flags without the train- prefix.
std::map<std::string, PresetFlag> train_flags() {
  std::map<std::string, PresetFlag> out;
  for (const auto& [flag, f] : preset_flags()) {
    if (f.path.rfind("train.", 0) == 0) out["--" + flag.substr(8)] = f;
    if (f.path.rfind("arch.", 0) == 0 || f.path == "seed" || f.path == "device") out[flag] = f;
  }

  return out;
}

// The long flags of `pointmaml CMD --help`.
std::set<std::string> help_flags(const std::string& cmd) {
  std::string out;
  EXPECT_EQ(sh(cmd + " --help", &out), 0) << out;
  std::set<std::string> flags;
  const std::regex re("(^|[ ,])(--[a-z0-9][a-z0-9-]*)");
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    // The option column: the first word of an indented line.
    if (std::regex_search(line, m, re) && line.rfind("  ", 0) == 0 && m.position(2) < 32) flags.insert(m[2]);
  }
  return flags;
}

const Json* at_path(const Json& j, const std::string& path) {
  const Json* cur = &j;
  std::istringstream in(path);
  std::string key;
  while (std::getline(in, key, '.')) {
    if (!cur->is_object() || !cur->contains(key)) return nullptr;
    cur = &cur->at(key);
  }
  return cur;
}

// Runs `cmd` with every flag of `table` that its --help lists; returns the flags used.
std::set<std::string> run_with_all(const std::string& cmd, const std::string& args,
                                   const std::map<std::string, PresetFlag>& table) {
  const std::set<std::string> have = help_flags(cmd);
  std::string line = cmd + " " + args;
  std::set<std::string> used;
  for (const auto& [flag, f] : table) {
    if (have.count(flag) == 0) continue;
    used.insert(flag);
    line += " " + flag + (f.value.empty() ? "" : " " + f.value);
  }
  std::string out;
  EXPECT_EQ(sh(line, &out), 0) << line << "\n" << out;
  return used;
}

void expect_recorded(const Json& config, const std::string& path, const Json& expected, const std::string& what) {
  const Json* v = at_path(config, path);
  ASSERT_NE(v, nullptr) << what << ": " << path << " not recorded in " << config.dump();
  if (expected.is_number_float()) {
    EXPECT_NEAR(v->get<double>(), expected.get<double>(), 1e-12) << what << " → " << path;
  } else {
    EXPECT_EQ(*v, expected) << what << " → " << path;
  }
}

}  // namespace

TEST(Flags, EveryMetaTrainFlagReachesTheRunsConfig) {
  const std::set<std::string> used =
      run_with_all("meta-train", "--blocks blocks/Area_1.h5 --out flags_mt --config " + kTiny, preset_flags());
  EXPECT_GE(used.size(), 25u);
  const Json config = load_json(path("flags_mt/config.json"));
  for (const std::string& flag : used) {
    const PresetFlag& f = preset_flags().at(flag);
    // meta_train records the run's seed, device and validation adaptation in its own section.
    std::string p = f.path;
    if (p == "seed" || p == "device") p = "meta_train." + p;
    if (p == "eval.maml.steps") p = "meta_train.eval_steps";
    if (p == "eval.maml.lr") p = "meta_train.eval_lr";
    expect_recorded(config, p, f.expected, "meta-train " + flag);
  }
  // The flags of parts meta-train does not read do not exist for it.
  for (const char* flag : {"--train-epochs", "--lr", "--batch", "--test-episodes", "--episodes-per-combination"})
    EXPECT_EQ(help_flags("meta-train").count(flag), 0u) << flag;
}

TEST(Flags, EveryTrainFlagReachesTheRunsConfig) {
  const auto table = train_flags();
  const std::set<std::string> used =
      run_with_all("train", "--blocks blocks/Area_1.h5 --out flags_tr --config " + kTiny, table);
  EXPECT_GE(used.size(), 11u);
  const Json config = load_json(path("flags_tr/config.json"));
  for (const std::string& flag : used) {
    const PresetFlag& f = table.at(flag);
    std::string p = f.path == "seed" || f.path == "device" ? "train." + f.path : f.path;
    expect_recorded(config, p, f.expected, "train " + flag);
  }
  for (const char* flag :
       {"--inner-lr", "--anil", "--bf16", "--meta-lr", "--val-episodes", "--test-episodes", "--eval-steps"})
    EXPECT_EQ(help_flags("train").count(flag), 0u) << flag;
}

TEST(Flags, EveryExperimentFlagReachesThePresetAndTheRuns) {
  auto table = preset_flags();
  table.erase("--episodes-per-combination");  // the methods table has no class combinations: refused (below)
  const std::set<std::string> used =
      run_with_all("experiment methods",
                   "--data blocks --out flags_exp --runs flags_runs --methods maml,finetune --config " + kTiny, table);
  EXPECT_GE(used.size(), 33u);
  const Json preset = load_json(path("flags_exp/methods.preset.json"));
  const Json meta = load_json(path("flags_runs/maml_A12345_1w2s/config.json"));
  const Json sup = load_json(path("flags_runs/pretrain_A12345/config.json"));
  for (const std::string& flag : used) {
    const PresetFlag& f = table.at(flag);
    expect_recorded(preset, f.path, f.expected, "experiment " + flag);
    if (f.path.rfind("meta_train.", 0) == 0 || f.path.rfind("arch.", 0) == 0)
      expect_recorded(meta, f.path, f.expected, flag);
    if (f.path.rfind("train.", 0) == 0) expect_recorded(sup, f.path, f.expected, flag);
  }
  // The table's test episodes: one, as --test-episodes asked.
  const Json results = load_json(path("flags_exp/methods.json"));
  EXPECT_EQ(results["results"]["maml"]["episodes"], 1) << results.dump().substr(0, 400);
}

TEST(Flags, FlagsAPresetPartDoesNotReadAreRefused) {
  std::string out;
  EXPECT_NE(sh("experiment cross-area --data blocks --out flags_x --config " + kTiny + " --k-shot 3", &out), 0);
  EXPECT_NE(out.find("--k-shot has no effect"), std::string::npos) << out;
  EXPECT_NE(sh("experiment nway-kshot --data blocks --out flags_x --config " + kTiny + " --train-lr 0.1", &out), 0);
  EXPECT_NE(out.find("--train-lr has no effect"), std::string::npos) << out;
  EXPECT_NE(sh("lr-sweep --data blocks --out flags_x --config " + kTiny + " --meta-lr 0.1", &out), 0);
  EXPECT_NE(out.find("--meta-lr has no effect"), std::string::npos) << out;
  EXPECT_NE(
      sh("meta-train --blocks blocks/Area_1.h5 --out flags_x --config " + kTiny + " --select-on test-classes", &out),
      0);
  EXPECT_NE(out.find("only the cross-class protocol"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(path("flags_x")));
}

TEST(Flags, APresetKeyThatDoesNotExistIsRefusedWithTheNearestName) {
  Json tiny = load_json(kTiny);
  tiny["meta_train"]["meta_lrr"] = 0.1;
  save_json(path("typo.json"), tiny);
  std::string out;
  EXPECT_NE(sh("meta-train --blocks blocks/Area_1.h5 --out flags_typo --config typo.json", &out), 0);
  EXPECT_NE(out.find("unknown key 'meta_train.meta_lrr'; did you mean 'meta_train.meta_lr'?"), std::string::npos)
      << out;
  // A preset made for other blocks is refused with the command that cuts them.
  tiny = load_json(kTiny);
  tiny["blocks"]["points"] = 256;
  save_json(path("other_blocks.json"), tiny);
  EXPECT_NE(sh("meta-train --blocks blocks/Area_1.h5 --out flags_typo --config other_blocks.json", &out), 0);
  EXPECT_NE(out.find("pointmaml blocks --points 256"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(path("flags_typo/last.ckpt")));
}

// The other commands bind each flag to a field of their options (CLI11 add_option/add_flag): each
// such field must be read by the command (the field itself, or the struct holding it passed on
// whole), or the flag would be accepted and ignored. Reads every command's source.
TEST(Flags, EveryCommandReadsEachFlagsField) {
  namespace fs = std::filesystem;
  const std::regex decl(R"re(add_(?:option|flag)\("([^"]+)",\s*([A-Za-z_][\w.>-]*))re");
  // Each source without its declaring lines: where a field must be read.
  std::map<std::string, std::string> rest;
  std::map<std::string, std::string> text;
  for (const auto& entry : fs::directory_iterator(std::string(PM_SOURCE_DIR) + "/src/pointmaml/cli")) {
    if (entry.path().extension() != ".cpp") continue;
    const std::string name = entry.path().filename().string();
    text[name] = read_file(entry.path().string());
    std::istringstream lines(text[name]);
    for (std::string line; std::getline(lines, line);)
      if (line.find("add_option(") == std::string::npos && line.find("add_flag(") == std::string::npos)
        rest[name] += line + "\n";
  }
  std::string all;
  for (const auto& [name, r] : rest) all += r;
  int checked = 0;
  for (const auto& [name, src] : text) {
    for (auto it = std::sregex_iterator(src.begin(), src.end(), decl); it != std::sregex_iterator(); ++it) {
      const std::string flag = (*it)[1];
      std::string field = (*it)[2];
      // A command's own options (o->...) are read in its file; the fields of a shared flags struct
      // or of the global options, wherever a command reads them.
      const bool own = field.rfind("o->", 0) == 0;
      if (own) field = field.substr(3);
      const std::string& where = own ? rest[name] : all;
      const std::string before = own ? "(?:\\bo\\.|\\bo->)" : "(?:^|[^\\w])";
      // The field, or a struct on its path passed on whole (followed by neither '.' nor a letter).
      bool read = false;
      for (size_t end = field.size(); end > 0 && !read;) {
        const std::string part = field.substr(0, end);
        std::string escaped;
        for (char c : part) escaped += (c == '.' ? std::string("\\.") : std::string(1, c));
        const std::string tail = end == field.size() ? "(?![\\w])" : "(?![\\w.])";
        read = std::regex_search(where, std::regex(before + escaped + tail));
        const size_t dot = part.rfind('.');
        end = dot == std::string::npos ? 0 : dot;
      }
      ++checked;
      EXPECT_TRUE(read) << name << ": " << flag << " sets " << field << ", which no command reads";
    }
  }
  EXPECT_GE(checked, 150);
}
