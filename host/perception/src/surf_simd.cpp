#include "surf_simd.hpp"

#include <opencv2/core/utility.hpp>

namespace relay::perception::detail {

bool have_avx2() {
#ifdef RELAY_SURF_AVX2
  static const bool cpu = __builtin_cpu_supports("avx2");
  return cpu && cv::useOptimized();
#else
  return false;
#endif
}

}  // namespace relay::perception::detail
