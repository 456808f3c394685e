#include "relay/db/error.hpp"

#include <libpq-fe.h>

namespace relay::db {

std::string one_line(std::string message) {
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  for (char& c : message) {
    if (c == '\n' || c == '\t') c = ' ';
  }
  return message;
}

namespace {
bool is_connection_sqlstate(const std::string& state) {
  return state.rfind("08", 0) == 0 || state == "57P01" || state == "57P02" || state == "57P03";
}
}  // namespace

void throw_result_error(const pg_result* result, const std::string& context, bool connection_ok) {
  std::string state;
  std::string message = "unknown error";
  if (result != nullptr) {
    if (const char* s = PQresultErrorField(result, PG_DIAG_SQLSTATE)) state = s;
    if (const char* primary = PQresultErrorField(result, PG_DIAG_MESSAGE_PRIMARY)) {
      message = primary;
      if (const char* detail = PQresultErrorField(result, PG_DIAG_MESSAGE_DETAIL)) {
        message += " (";
        message += detail;
        message += ")";
      }
    } else if (const char* m = PQresultErrorMessage(result); m != nullptr && *m != '\0') {
      message = m;
    }
  }
  std::string what = context + ": " + one_line(message);
  if (!state.empty()) what += " [SQLSTATE " + state + "]";
  if (is_connection_sqlstate(state) || (state.empty() && !connection_ok)) {
    throw ConnectionError(what, state);
  }
  throw DbError(what, state);
}

}  // namespace relay::db
