#include "relay/dbcli/table_printer.hpp"

#include <algorithm>

#include "relay/cli/cli.hpp"

namespace relay::dbcli {

OutputFormat parse_output_format(const std::string& text) {
  if (text == "table") return OutputFormat::kTable;
  if (text == "csv") return OutputFormat::kCsv;
  throw cli::UsageError("--format: \"" + text + "\" is not one of table, csv");
}

namespace {

std::string csv_field(const std::string& value) {
  if (value.find_first_of(",\"\n\r") == std::string::npos) return value;
  std::string out = "\"";
  for (char c : value) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

void print_rows(std::ostream& out, const std::vector<std::string>& header,
                const std::vector<std::vector<std::string>>& rows, OutputFormat format) {
  if (format == OutputFormat::kCsv) {
    for (std::size_t c = 0; c < header.size(); ++c) out << (c ? "," : "") << csv_field(header[c]);
    out << "\n";
    for (const auto& row : rows) {
      for (std::size_t c = 0; c < row.size(); ++c) out << (c ? "," : "") << csv_field(row[c]);
      out << "\n";
    }
    return;
  }
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size() && c < width.size(); ++c) {
      width[c] = std::max(width[c], row[c].size());
    }
  }
  auto line = [&](const std::vector<std::string>& cells) {
    for (std::size_t c = 0; c < width.size(); ++c) {
      const std::string& v = c < cells.size() ? cells[c] : std::string();
      out << (c ? " | " : " ") << v << std::string(width[c] - v.size(), ' ');
    }
    out << "\n";
  };
  line(header);
  for (std::size_t c = 0; c < width.size(); ++c) {
    out << (c ? "-+-" : "-") << std::string(width[c], '-');
  }
  out << "-\n";
  for (const auto& row : rows) line(row);
  out << "(" << rows.size() << (rows.size() == 1 ? " row)\n" : " rows)\n");
}

void print_result(std::ostream& out, const db::Result& result, OutputFormat format) {
  std::vector<std::string> header;
  for (int c = 0; c < result.columns(); ++c) header.push_back(result.column_name(c));
  std::vector<std::vector<std::string>> rows(result.rows());
  for (int r = 0; r < result.rows(); ++r) {
    for (int c = 0; c < result.columns(); ++c) rows[r].emplace_back(result.text(r, c));
  }
  print_rows(out, header, rows, format);
}

}  // namespace relay::dbcli
