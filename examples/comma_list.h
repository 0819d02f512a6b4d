// Splits a comma-separated flag value ("asker,irls,ceres") into its
// non-empty items; shared by the example binaries.
#ifndef CERES_ASKER_EXAMPLES_COMMA_LIST_H_
#define CERES_ASKER_EXAMPLES_COMMA_LIST_H_

#include <sstream>
#include <string>
#include <vector>

namespace ceres_asker {

inline std::vector<std::string> SplitCommaList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace ceres_asker

#endif  // CERES_ASKER_EXAMPLES_COMMA_LIST_H_
