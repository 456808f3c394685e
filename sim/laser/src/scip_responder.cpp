#include "relay/sim_laser/scip_responder.hpp"

#include <algorithm>
#include <cctype>

namespace relay::sim_laser {

using relay::laser::ScanEncoding;
using relay::laser::ScipCodec;

namespace {

bool all_digits(std::string_view text) {
  return !text.empty() &&
         std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); });
}

int to_int(std::string_view digits) {
  int value = 0;
  for (char c : digits) value = value * 10 + (c - '0');
  return value;
}

// Letters, digits, blank and . _ + @ are the characters the specification allows in a tag.
bool valid_tag(std::string_view tag) {
  return std::all_of(tag.begin(), tag.end(), [](unsigned char c) {
    return std::isalnum(c) || c == ' ' || c == '.' || c == '_' || c == '+' || c == '@';
  });
}

std::string two_digits(int value) {
  const std::string s = std::to_string(value);
  return s.size() >= 2 ? s : "0" + s;
}

}  // namespace

ScipResponder::ScipResponder(SensorIdentity identity) : identity_(std::move(identity)) {}

std::vector<std::uint32_t> ScipResponder::select_steps(std::span<const std::uint32_t> full_scan,
                                                       int start, int end, int cluster) const {
  cluster = std::max(cluster, 1);
  std::vector<std::uint32_t> out;
  out.reserve(static_cast<std::size_t>((end - start + cluster) / cluster));
  for (int first = start; first <= end; first += cluster) {
    std::uint32_t best_valid = 0;
    bool have_valid = false;
    std::uint32_t first_error = 0;
    for (int step = first; step < first + cluster && step <= end; ++step) {
      const auto index = static_cast<std::size_t>(step - identity_.amin);
      const std::uint32_t value = index < full_scan.size() ? full_scan[index] : 0U;
      if (value >= static_cast<std::uint32_t>(identity_.dmin_mm)) {
        best_valid = have_valid ? std::min(best_valid, value) : value;
        have_valid = true;
      } else if (step == first) {
        first_error = value;
      }
    }
    out.push_back(have_valid ? best_valid : first_error);
  }
  return out;
}

std::string ScipResponder::encode_data(const StreamRequest& request,
                                       std::span<const std::uint32_t> full_scan) const {
  const auto ranges =
      select_steps(full_scan, request.start_step, request.end_step, request.cluster_count);
  std::vector<std::uint32_t> intensities;
  if (request.encoding == ScanEncoding::kThreeCharIntensity) {
    // Synthetic but plausible: nearer surfaces return more light, error codes none.
    intensities.reserve(ranges.size());
    for (const auto r : ranges) {
      intensities.push_back(r < static_cast<std::uint32_t>(identity_.dmin_mm)
                                ? 0U
                                : 4000U - std::min<std::uint32_t>(r / 10U, 3000U));
    }
  }
  return ScipCodec::encode_scan_payload(ranges, intensities, request.encoding);
}

ScipResponder::ParsedMeasurement ScipResponder::parse_measurement(std::string_view line) const {
  ParsedMeasurement parsed;
  parsed.request.command = std::string(line);
  const std::string_view symbol = line.substr(0, 2);
  parsed.request.encoding = symbol[1] == 'S'   ? ScanEncoding::kTwoChar
                            : symbol[1] == 'E' ? ScanEncoding::kThreeCharIntensity
                                               : ScanEncoding::kThreeChar;
  std::string_view parameters = line.substr(2);
  if (const auto semicolon = parameters.find(';'); semicolon != std::string_view::npos) {
    const std::string_view tag = parameters.substr(semicolon + 1);
    if (tag.size() > 16) {
      parsed.status = "0G";
      return parsed;
    }
    if (!valid_tag(tag)) {
      parsed.status = "0H";
      return parsed;
    }
    parameters = parameters.substr(0, semicolon);
  }
  const bool multi = symbol[0] == 'M';
  if (parameters.size() != (multi ? 13U : 10U)) {
    parsed.status = "0C";
    return parsed;
  }
  const std::string_view start = parameters.substr(0, 4);
  const std::string_view end = parameters.substr(4, 4);
  const std::string_view cluster = parameters.substr(8, 2);
  if (!all_digits(start)) {
    parsed.status = "01";
  } else if (!all_digits(end)) {
    parsed.status = "02";
  } else if (!all_digits(cluster)) {
    parsed.status = "03";
  } else if (to_int(end) > identity_.amax || to_int(start) < identity_.amin) {
    parsed.status = "04";
  } else if (to_int(end) < to_int(start)) {
    parsed.status = "05";
  } else if (multi && !all_digits(parameters.substr(10, 1))) {
    parsed.status = "06";
  } else if (multi && !all_digits(parameters.substr(11, 2))) {
    parsed.status = "07";
  } else {
    parsed.status = "00";
    parsed.request.start_step = to_int(start);
    parsed.request.end_step = to_int(end);
    parsed.request.cluster_count = to_int(cluster);
    if (multi) {
      parsed.request.scan_interval = to_int(parameters.substr(10, 1));
      parsed.request.number_of_scans = to_int(parameters.substr(11, 2));
    }
  }
  return parsed;
}

std::string ScipResponder::stream_block(const StreamRequest& request, int remaining,
                                        std::uint32_t timestamp_ms,
                                        std::span<const std::uint32_t> full_scan) const {
  // The data echo is the command with its scan count replaced by the scans still to come.
  std::string echo = request.command;
  echo.replace(13, 2, two_digits(std::clamp(remaining, 0, 99)));
  return ScipCodec::encode_scan_reply(echo, "99", timestamp_ms, encode_data(request, full_scan));
}

ScipResponder::Outcome ScipResponder::handle(std::string_view line, std::uint32_t timestamp_ms,
                                             const ScanSource& scan) {
  Outcome out;
  const std::string echo(line);
  if (line == "SCIP2.0") {
    // Already in SCIP 2.0: the switch command is answered like an unknown one, as a UST does.
    out.reply = ScipCodec::encode_status_reply(echo, "0E");
    return out;
  }
  const std::string_view symbol = line.substr(0, std::min<std::size_t>(2, line.size()));
  std::string_view rest = line.substr(symbol.size());
  // Commands without parameters may still carry a tag.
  const bool bare = rest.empty() || rest.front() == ';';
  if (bare && symbol == "BM") {
    out.reply = ScipCodec::encode_status_reply(echo, laser_on_ ? "02" : "00");
    laser_on_ = true;
    return out;
  }
  if (bare && (symbol == "QT" || symbol == "RS")) {
    laser_on_ = false;
    out.stop_stream = true;
    out.reply = ScipCodec::encode_status_reply(echo, "00");
    return out;
  }
  if (bare && symbol == "VV") {
    const std::vector<std::pair<std::string, std::string>> fields{{"VEND", identity_.vendor},
                                                                  {"PROD", identity_.product},
                                                                  {"FIRM", identity_.firmware},
                                                                  {"PROT", identity_.protocol},
                                                                  {"SERI", identity_.serial}};
    out.reply = ScipCodec::encode_key_value_reply(echo, "00", fields);
    return out;
  }
  if (bare && symbol == "PP") {
    const std::vector<std::pair<std::string, std::string>> fields{
        {"MODL", identity_.model},
        {"DMIN", std::to_string(identity_.dmin_mm)},
        {"DMAX", std::to_string(identity_.dmax_mm)},
        {"ARES", std::to_string(identity_.ares)},
        {"AMIN", std::to_string(identity_.amin)},
        {"AMAX", std::to_string(identity_.amax)},
        {"AFRT", std::to_string(identity_.afrt)},
        {"SCAN", std::to_string(identity_.scan_rpm)}};
    out.reply = ScipCodec::encode_key_value_reply(echo, "00", fields);
    return out;
  }
  if (bare && symbol == "II") {
    const std::vector<std::pair<std::string, std::string>> fields{
        {"MODL", identity_.model},
        {"LASR", laser_on_ ? "ON" : "OFF"},
        {"SCSP", std::to_string(identity_.scan_rpm)},
        {"MESM", "Measuring by Normal Mode"},
        {"SBPS", "Ethernet 100 [Mbps]"},
        {"TIME", ScipCodec::encode_value(timestamp_ms % relay::laser::kScipTimestampModulus, 4)},
        {"STAT", "Stable 000 no error."}};
    out.reply = ScipCodec::encode_key_value_reply(echo, "00", fields);
    return out;
  }
  const bool measurement = symbol.size() == 2 && (symbol[0] == 'M' || symbol[0] == 'G') &&
                           (symbol[1] == 'D' || symbol[1] == 'S' || symbol[1] == 'E');
  if (!measurement) {
    out.reply = ScipCodec::encode_status_reply(echo, "0E");
    return out;
  }
  ParsedMeasurement parsed = parse_measurement(line);
  if (parsed.status != "00") {
    out.reply = ScipCodec::encode_status_reply(echo, parsed.status);
    return out;
  }
  if (symbol[0] == 'M') {
    laser_on_ = true;  // MD/MS/ME switch the laser on by themselves
    out.reply = ScipCodec::encode_status_reply(echo, "00");
    out.start_stream = std::move(parsed.request);
    return out;
  }
  if (!laser_on_) {
    out.reply = ScipCodec::encode_status_reply(echo, "10");
    return out;
  }
  const std::vector<std::uint32_t> full = scan();
  out.reply =
      ScipCodec::encode_scan_reply(echo, "00", timestamp_ms, encode_data(parsed.request, full));
  return out;
}

}  // namespace relay::sim_laser
