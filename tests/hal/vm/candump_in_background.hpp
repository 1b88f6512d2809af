// Helpers for the tests inside the SocketCAN VM that run can-utils' candump
// in the background: start it, know when it has bound its socket (it is
// then listed in /proc/net/can/), and read its log once complete.
#pragma once

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "lsre/hal/candump_log.hpp"

namespace lsre::test {

/// Filters registered on vcan0, over every receive list of /proc/net/can/
/// (a socket's filters land in the list that fits them: all, single ids,
/// masks, errors). Rows look like "   vcan0     000    00000000  ...  raw";
/// "(vcan0: no entry)" is not one.
inline int receivers_on_vcan0() {
  int count = 0;
  for (const char* list_name :
       {"rcvlist_all", "rcvlist_fil", "rcvlist_inv", "rcvlist_sff", "rcvlist_eff", "rcvlist_err"}) {
    std::ifstream list(std::string("/proc/net/can/") + list_name);
    for (std::string line; std::getline(list, line);) {
      if (line.find("vcan0 ") != std::string::npos) ++count;
    }
  }
  return count;
}

/// Starts `candump -L <arguments>` writing to `path`; true once it has bound (within 5 s).
inline bool start_candump(const std::string& arguments, const std::string& path) {
  const int before = receivers_on_vcan0();
  if (std::system(("candump -L " + arguments + " > " + path + " 2>&1 &").c_str()) != 0) return false;
  for (int i = 0; i < 500; ++i) {
    if (receivers_on_vcan0() > before) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

/// The frames candump logged, once there are `expected` of them (or after 5 s).
inline std::vector<hal::CandumpRecord> read_log_when_complete(const std::string& path, std::size_t expected) {
  std::vector<hal::CandumpRecord> records;
  for (int i = 0; i < 500 && records.size() < expected; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    records.clear();
    hal::CandumpLogReader reader(path);
    for (hal::CandumpRecord record; reader.next(record);) records.push_back(record);
  }
  return records;
}

}  // namespace lsre::test
