#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "relay/host/host_daemon.hpp"
#include "relay/outbox/outbox.hpp"

namespace relay::host {

struct CameraConfig {
  std::string source;  // empty: no camera; "synth", a video file, an image pattern, /dev/videoN
  std::string template_image = "/usr/share/doc/opencv-doc/examples/data/box.png";
  double template_width_mm = 200.0;
  double max_fps = 15.0;
};

// Everything relay-host can be told; every field is documented with its default in README.md.
struct HostConfig {
  std::optional<std::string> db;
  HostDaemonOptions daemon;
  outbox::OutboxOptions outbox;
  CameraConfig camera;
};

// Reads a JSON config file (unknown keys and bad values are cli::UsageError naming the key).
HostConfig load_host_config(const std::filesystem::path& file);

}  // namespace relay::host
