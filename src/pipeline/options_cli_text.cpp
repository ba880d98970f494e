// The command line's text for a plan option as the JSON its configuration key takes
// (options_schema.hpp, cliValueToJson): numbers, switches, comma lists of numbers, JSON as it is.
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

#include "spraypath/options_schema.hpp"

namespace spraypath {

using nlohmann::json;

std::string cliValueToJson(std::string_view text) {
  if (text == "true" || text == "false" || text == "null") return std::string(text);
  if (!text.empty() && (text.front() == '{' || text.front() == '[')) {  // JSON as it is (a zone, a list)
    const json given = json::parse(text, nullptr, false);
    if (!given.is_discarded()) return given.dump();
  }
  auto number = [](std::string_view t, json& out) {
    while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
    while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    if (t.empty()) return false;
    long long i = 0;
    if (auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), i); ec == std::errc() && p == t.data() + t.size()) {
      out = i;
      return true;
    }
    double d = 0;
    if (auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), d);
        ec == std::errc() && p == t.data() + t.size() && std::isfinite(d)) {
      out = d;
      return true;
    }
    return false;
  };
  json one;
  if (number(text, one)) return one.dump();
  if (text.find(',') != std::string_view::npos) {
    json list = json::array();
    std::size_t at = 0;
    while (true) {
      const std::size_t comma = text.find(',', at);
      json x;
      if (!number(text.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at), x)) break;
      list.push_back(x);
      if (comma == std::string_view::npos) return list.dump();
      at = comma + 1;
    }
  }
  return json(std::string(text)).dump();
}

}  // namespace spraypath
