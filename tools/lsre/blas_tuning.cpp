// OpenBLAS set-up (see blas_tuning.hpp).
#include "blas_tuning.hpp"

#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>

namespace lsre::tools {

void tune_openblas(char** argv) {
  using CoreName = char* (*)();
  using SetThreads = void (*)(int);
  const auto core_name = reinterpret_cast<CoreName>(::dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  if (core_name == nullptr) return;  // not linked with OpenBLAS
  if (std::getenv("OPENBLAS_NUM_THREADS") == nullptr) {
    if (const auto set_threads = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
      set_threads(1);
    }
  }
  if (std::getenv("OPENBLAS_CORETYPE") != nullptr || std::strcmp(core_name(), "Prescott") != 0) return;
  __builtin_cpu_init();
  const char* core = __builtin_cpu_supports("avx512f") ? "SkylakeX"
                     : __builtin_cpu_supports("avx2")  ? "Haswell"
                                                       : nullptr;
  if (core == nullptr) return;
  ::setenv("OPENBLAS_CORETYPE", core, 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: carry on with Prescott
}

}  // namespace lsre::tools
