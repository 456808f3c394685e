#pragma once

#include <memory>
#include <string>
#include <vector>

#include "relay/dbcli/scan_rows.hpp"

namespace relay::dbcli {

// The schema the write benchmark works in, so that it can empty its tables freely without ever
// touching recorded history.
inline constexpr const char* kBenchSchema = "relay_bench";

// One way of getting a transmission into PostgreSQL. open() runs before timing starts (a real
// writer keeps its connection); write() is what the benchmark times.
class WriteMethod {
 public:
  virtual ~WriteMethod() = default;
  virtual std::string name() const = 0;
  virtual std::string description() const = 0;
  // True when a transmission is stored as one laser_scans row rather than 1081 laser_points rows.
  virtual bool stores_array_row() const { return false; }
  virtual void open(const std::string& dsn) = 0;
  virtual void write(const Transmission& transmission) = 0;
  virtual void close() = 0;
};

std::vector<std::string> write_method_names();
// nullptr for an unknown name.
std::unique_ptr<WriteMethod> make_write_method(const std::string& name);

}  // namespace relay::dbcli
