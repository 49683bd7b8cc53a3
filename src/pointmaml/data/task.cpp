#include "pointmaml/data/task.h"

#include <cstddef>

namespace pointmaml {

int Task::label_of_class(int c) const {
  for (std::size_t i = 0; i < classes.size(); ++i) {
    if (classes[i] == c) return static_cast<int>(i) + (background ? 1 : 0);
  }
  return 0;
}

}  // namespace pointmaml
