#include "relay/can/can_frame.hpp"

namespace relay::can {

std::string to_string(const CanFrame& frame) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string text = "0x";
  // Extended ids always print 8 digits so that 0x00000601 is never mistaken for the standard 0x601.
  const int digits = frame.extended ? 8 : 3;
  for (int i = digits - 1; i >= 0; --i) text.push_back(kHex[(frame.id >> (4 * i)) & 0xF]);
  if (frame.extended) text += " EXT";
  text += " [" + std::to_string(frame.dlc) + "]";
  if (frame.remote) {
    text += " RTR";
    return text;
  }
  const std::size_t shown = frame.dlc <= frame.data.size() ? frame.dlc : frame.data.size();
  for (std::size_t i = 0; i < shown; ++i) {
    text.push_back(' ');
    text.push_back(kHex[frame.data[i] >> 4]);
    text.push_back(kHex[frame.data[i] & 0xF]);
  }
  return text;
}

}  // namespace relay::can
