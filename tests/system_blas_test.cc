// The BLAS CHOLMOD calls is the system's selected libblas.so.3
// (cmake/SystemBlas.cmake): a program linked against Debian's Ceres target
// as it comes loads ATLAS' libf77blas.so.3 directly, and its dgemm_ then
// shadows the one of whatever libblas.so.3 update-alternatives selects.
#include <dlfcn.h>

#include <string>

#include "cholmod.h"
#include "gtest/gtest.h"

namespace {

std::string ObjectOf(void* symbol) {
  Dl_info info;
  if (symbol == nullptr || dladdr(symbol, &info) == 0 || info.dli_fname == nullptr) {
    return "(none)";
  }
  return info.dli_fname;
}

TEST(SystemBlas, CholmodsDgemmIsTheSelectedLibblas) {
  // CHOLMOD is what needs libblas.so.3 here; keep it linked in.
  cholmod_common common;
  ASSERT_TRUE(cholmod_start(&common));
  cholmod_finish(&common);

  void* blas = dlopen("libblas.so.3", RTLD_LAZY | RTLD_NOLOAD);
  ASSERT_NE(blas, nullptr) << "libblas.so.3 is not loaded: " << dlerror();
  // libblas.so.3's own dgemm_ (from it or the library it wraps) and the one
  // the process' global lookup finds, which is the one CHOLMOD's calls bind to.
  void* selected = dlsym(blas, "dgemm_");
  void* bound = dlsym(RTLD_DEFAULT, "dgemm_");
  dlclose(blas);
  ASSERT_NE(selected, nullptr);
  EXPECT_EQ(selected, bound) << "dgemm_ binds to " << ObjectOf(bound)
                             << ", the selected libblas.so.3's is in " << ObjectOf(selected);
}

}  // namespace
