#include "ceres_asker/version.h"

#define CERES_ASKER_STRINGIFY2(x) #x
#define CERES_ASKER_STRINGIFY(x) CERES_ASKER_STRINGIFY2(x)

namespace ceres_asker {

const char* VersionString() {
  return CERES_ASKER_STRINGIFY(CERES_ASKER_VERSION_MAJOR) "." CERES_ASKER_STRINGIFY(
      CERES_ASKER_VERSION_MINOR) "." CERES_ASKER_STRINGIFY(CERES_ASKER_VERSION_PATCH);
}

}  // namespace ceres_asker
