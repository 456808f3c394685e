#include "relay/bench/perception_bench.hpp"
#include "relay/cli/cli.hpp"

namespace relay::bench {

std::optional<PerceptionBenchOptions> parse_perception_bench_options(
    const std::vector<std::string>& args) {
  namespace po = cli::po;
  PerceptionBenchOptions o;
  po::options_description options(
      "relay-host bench perception [options]: SURF / SIFT / ORB detect+describe times (full "
      "frame, GMM region, window of attention), matching quality on graf1->graf3 and "
      "box->box_in_scene, per-frame pipeline fps");
  options.add_options()("out", po::value<std::string>(&o.out)->default_value(o.out),
                        "output directory")(
      "frames", po::value<int>(&o.frames)->default_value(o.frames), "timed frames (>= 1)")(
      "threads", po::value<int>(&o.threads)->default_value(o.threads),
      "threads for the multi-threaded runs (0 = all cores)")(
      "data", po::value<std::string>(&o.data)->default_value(o.data),
      "OpenCV sample data directory (box.png, graf1.png, H1to3p.xml, ...)")(
      "malloc", po::value<std::string>(&o.malloc_mode)->default_value(o.malloc_mode),
      "keep (freed memory stays with the process) | default (glibc's trimming)");
  if (!cli::parse_command(options, args)) return std::nullopt;
  if (o.frames < 1) throw cli::UsageError("--frames must be >= 1");
  if (o.threads < 0) throw cli::UsageError("--threads must be >= 0");
  if (o.malloc_mode != "keep" && o.malloc_mode != "default") {
    throw cli::UsageError("--malloc must be keep|default");
  }
  return o;
}

}  // namespace relay::bench
