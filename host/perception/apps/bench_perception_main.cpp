#include "relay/perception/perception_bench.hpp"

int main(int argc, char** argv) {
  return relay::perception::run_perception_bench(argc, argv);
}
