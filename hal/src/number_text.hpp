// A number as hal's error messages write it: printf's %g (13.6136, 1e+09).
// Internal to hal/src.
#pragma once

#include <cstdio>
#include <string>

namespace lsre::hal {

inline std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", value);
  return text;
}

}  // namespace lsre::hal
