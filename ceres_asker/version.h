/// \file
/// The library's version, in one place. CMake reads the three numbers below.
#ifndef CERES_ASKER_VERSION_H_
#define CERES_ASKER_VERSION_H_

#define CERES_ASKER_VERSION_MAJOR 1
#define CERES_ASKER_VERSION_MINOR 0
#define CERES_ASKER_VERSION_PATCH 0

namespace ceres_asker {

/// "MAJOR.MINOR.PATCH", e.g. "1.0.0".
const char* VersionString();

}  // namespace ceres_asker

#endif  // CERES_ASKER_VERSION_H_
