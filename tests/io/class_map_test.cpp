#include "pointmaml/io/class_map.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "pointmaml/core/check.h"
#include "pointmaml/core/log.h"
#include "pointmaml/io/room.h"

namespace fs = std::filesystem;
using namespace pointmaml;

namespace {

class ClassMapFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pm_class_map_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& text) {
    const std::string path = (dir_ / ("map" + std::to_string(n_++) + ".txt")).string();
    std::ofstream(path) << text;
    return path;
  }
  // The error message of loading `text`, with the file's path replaced by "F".
  std::string error_of(const std::string& text) {
    const std::string path = write(text);
    try {
      ClassMap::load(path);
    } catch (const Error& e) {
      std::string m = e.what();
      if (m.rfind(path, 0) == 0) m = "F" + m.substr(path.size());
      return m;
    }
    return "no error";
  }

  fs::path dir_;
  int n_ = 0;
};

}  // namespace

TEST(ClassMap, DefaultIsS3disThirteenWithUnknownToClutter) {
  const auto& names = s3dis_class_names();
  ASSERT_EQ(names.size(), 13u);
  EXPECT_EQ(names.front(), "ceiling");
  EXPECT_EQ(names[7], "table");
  EXPECT_EQ(names.back(), "clutter");
  const ClassMap m;
  EXPECT_EQ(m.names(), names);
  for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(m.index_of(names[i]), static_cast<int>(i));
  EXPECT_EQ(m.index_of("Wall"), 2);  // case-insensitive
  bool unknown = false;
  EXPECT_EQ(m.index_of("stairs", &unknown), 12);
  EXPECT_TRUE(unknown);
  EXPECT_EQ(m.index_of("stairs"), 12);  // warned once only; same answer
  EXPECT_EQ(m.unknown_index(), 12);
}

TEST_F(ClassMapFile, AliasesByNameAndIndexWithCommentsAndBlankLines) {
  const ClassMap m =
      ClassMap::load(write("# S3DIS plus aliases\n\nstairs clutter   # PointNet's choice\npillar 4\n"
                           "  Pole  pillar\n"));
  EXPECT_EQ(m.num_classes(), 13);
  EXPECT_EQ(m.index_of("stairs"), 12);
  EXPECT_EQ(m.index_of("pillar"), 4);
  EXPECT_EQ(m.index_of("pole"), 4);
  EXPECT_EQ(m.index_of("wall"), 2);
}

TEST_F(ClassMapFile, CustomClassListForAnotherDataset) {
  const ClassMap m = ClassMap::load(write("classes ground tree building\nunknown ground\ngrass ground\nshrub 1\n"));
  EXPECT_EQ(m.names(), (std::vector<std::string>{"ground", "tree", "building"}));
  EXPECT_EQ(m.index_of("building"), 2);
  EXPECT_EQ(m.index_of("grass"), 0);
  EXPECT_EQ(m.index_of("shrub"), 1);
  // The file's own `unknown ground` line asked for it: no warning (Oakland's map names its
  // fallback for a dozen unlisted codes, each read of a tile would warn of each).
  log::reset_warning_count();
  EXPECT_EQ(m.index_of("car"), 0);
  EXPECT_EQ(m.index_of("rock"), 0);
  EXPECT_EQ(log::warning_count(), 0);
  const ClassMap s3dis;  // its fallback (clutter) is implicit: a warning, once per name
  EXPECT_EQ(s3dis.index_of("stairs-landing"), 12);
  EXPECT_EQ(s3dis.index_of("stairs-landing"), 12);
  EXPECT_EQ(log::warning_count(), 1);

  const ClassMap strict = ClassMap::load(write("classes ground tree\n"));
  EXPECT_EQ(strict.unknown_index(), -1);
  try {
    strict.index_of("car");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("class 'car': expected one of [ground tree]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("`car <class>`"), std::string::npos) << e.what();
  }
  const ClassMap s3dis_strict = ClassMap::load(write("unknown error\n"));
  EXPECT_THROW(s3dis_strict.index_of("stairs"), Error);
}

TEST_F(ClassMapFile, BadLinesNamePathAndLine) {
  EXPECT_EQ(error_of("stairs clutter extra\n"),
            "F:1: expected `name index` or `name othername`, got 3 words: 'stairs clutter extra'");
  EXPECT_NE(error_of("\n# c\nstairs 13\n").find("F:3: expected a class index 0..12 or one of the classes [ceiling"),
            std::string::npos);
  EXPECT_NE(error_of("stairs stepladder\n").find("F:1: expected a class index"), std::string::npos);
  EXPECT_EQ(error_of("stairs clutter\nclasses a b\n"), "F:2: expected the `classes` line before any mapping line");
  EXPECT_EQ(error_of("classes a b a\n"), "F:1: expected distinct class names, got 'a' twice");
  EXPECT_EQ(error_of("classes a b\nclasses c\n"), "F:2: expected one `classes` line, got a second one");
  EXPECT_EQ(error_of("classes\n"), "F:1: expected `classes name1 name2 ...`, got no names");
  EXPECT_EQ(error_of("x wall\nx floor\n"), "F:2: 'x' already maps to wall, got a second mapping to floor");
  EXPECT_EQ(error_of("\nunknown nothing\n"),
            "F:2: expected `unknown` to name a class, an index or `error`, got 'nothing'");
  EXPECT_EQ(error_of("classes 3 b\n"), "F:1: expected class names, got the number '3'");
}

TEST_F(ClassMapFile, MissingFileIsAnError) {
  const std::string path = (dir_ / "nope.txt").string();
  try {
    ClassMap::load(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  EXPECT_EQ(ClassMap::load_or_default("").num_classes(), 13);
}

TEST(ClassMap, LabelNamesOfACloudAreItsOwnOrS3disOrNumbered) {
  Room r;
  r.xyz.assign(9, 0.0f);
  r.label = {1, 20, 30};  // mOSD's table and two object ids: no S3DIS classes
  const std::vector<std::string> ids = label_names_of(r);
  ASSERT_EQ(ids.size(), 31u);
  EXPECT_EQ(ids[1], "class 1");
  EXPECT_EQ(ids[30], "class 30");
  r.label = {0, 2, 12};
  EXPECT_EQ(label_names_of(r), s3dis_class_names());
  r.class_names = {"ground", "tree", "clutter"};
  EXPECT_EQ(label_names_of(r), r.class_names);
  r.class_names.clear();
  r.label = {1400, 1200, 1004};  // Oakland's codes: a class map's job; the numbered names stop
  EXPECT_EQ(label_names_of(r).size(), static_cast<size_t>(kMaxGenericClasses));
}
