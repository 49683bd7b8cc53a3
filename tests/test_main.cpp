#include <gtest/gtest.h>

#include "pointmaml/core/progress.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  pointmaml::ProgressBar::set_enabled(false);
  return RUN_ALL_TESTS();
}
