// No checkpoint selection reads the test classes' labels: a cross-class run whose test-class labels
// are shuffled among the test classes selects the same checkpoint, bit for bit; the field's
// selection (`--select-on test-classes`), which does read them, is what makes this test able to fail.
#include <gtest/gtest.h>

#include <algorithm>

#include "cli/cli_fixture.h"
#include "pointmaml/core/atomic_file.h"
#include "pointmaml/data/block_store.h"
#include "pointmaml/data/protocols.h"
#include "pointmaml/model/checkpoint.h"

using namespace pointmaml;
using namespace pointmaml::testing;

namespace {

// The blocks with each test class c relabelled as the next test class (a cycle): the training
// classes, and which blocks hold some test class, are unchanged.
void shuffle_test_labels(const std::string& in, const std::string& out, const std::vector<int>& test) {
  BlockSet b = load_blocks(in);
  for (uint8_t& l : b.label) {
    const auto it = std::find(test.begin(), test.end(), static_cast<int>(l));
    if (it != test.end()) l = static_cast<uint8_t>(*(it + 1 == test.end() ? test.begin() : it + 1));
  }
  save_blocks(out, b);
}

Checkpoint run(const std::string& name, const std::string& blocks, const std::string& extra) {
  std::string out;
  EXPECT_EQ(sh("meta-train --protocol cross-class --fold 0 --blocks " + blocks + " --out " + name + " --config " +
                   kTiny + " --no-resume --epochs 3 --val-episodes 4 " + extra,
               &out),
            0)
      << out;
  return load_checkpoint(path(name + "/best.ckpt"));
}

TEST(Leakage, CheckpointSelectionNeverReadsTestClassLabels) {
  const std::vector<int> test = make_protocol("cross-class", 0).test_classes;
  ASSERT_GE(test.size(), 2u);
  for (const char* a : {"Area_1", "Area_2"})
    shuffle_test_labels(path(std::string("blocks/") + a + ".h5"), path(std::string("shuffled_") + a + ".h5"), test);
  const std::string real = "blocks/Area_1.h5 blocks/Area_2.h5", shuffled = "shuffled_Area_1.h5 shuffled_Area_2.h5";
  const Checkpoint a = run("sel_real", real, "");
  const Checkpoint b = run("sel_shuffled", shuffled, "");
  EXPECT_EQ(a.state["step"], b.state["step"]);
  EXPECT_EQ(a.state["best_val_miou"], b.state["best_val_miou"]);
  for (const auto& name : a.params().names()) EXPECT_TRUE(a.params()[name].equal(b.params()[name])) << name;
  // The field's selection reads the test classes: its validation score moves with their labels.
  const Checkpoint c = run("sel_field_real", real, "--select-on test-classes");
  const Checkpoint d = run("sel_field_shuffled", shuffled, "--select-on test-classes");
  EXPECT_NE(c.state["best_val_miou"], d.state["best_val_miou"]);
}

}  // namespace
