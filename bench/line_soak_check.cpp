// Checks a line-mode run against the stream's ground truth (scripts/soak.sh): every true part
// planned exactly once, none lost, merged or extra; prints latency p50/p99/max and memory.
// Usage: spraypath_soak_check TRUTH.json EVENTS.jsonl   (exit 1 when a part is lost or merged)
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <numeric>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

using json = nlohmann::json;

namespace {
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1];
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: spraypath_soak_check TRUTH.json EVENTS.jsonl\n";
    return 2;
  }
  std::ifstream tf(argv[1]);
  const json truth = json::parse(tf);
  const auto& parts = truth.at("parts");
  std::map<std::uint64_t, json> completed;  // by sequence
  std::map<std::uint64_t, json> planned;
  std::size_t failed = 0;
  json finished;
  std::ifstream ef(argv[2]);
  for (std::string line; std::getline(ef, line);) {
    const json e = json::parse(line);
    const std::string ev = e.at("event");
    if (ev == "part_completed")
      completed[e.at("part").get<std::uint64_t>()] = e;
    else if (ev == "part_planned")
      planned[e.at("part").get<std::uint64_t>()] = e;
    else if (ev == "part_failed")
      ++failed;
    else if (ev == "line_finished")
      finished = e;
  }
  // Each found part must lie in exactly one true box, grown by 55 mm: the outliers a real sensor
  // returns round a part (reflections within 50 mm, mixed pixels off its rims) travel with it.
  // Each true part found once (a part split in two is found twice; two merged lie in neither box).
  constexpr double kSlackMm = 55;
  std::vector<int> found(parts.size(), 0);
  std::size_t outside = 0, ambiguous = 0;
  for (const auto& [seq, e] : completed) {
    const auto& b = e.at("box_mm");
    int hits = 0;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const auto& lo = parts[k].at("min_mm");
      const auto& hi = parts[k].at("max_mm");
      if (b[0] >= lo[0].get<double>() - kSlackMm && b[2] <= hi[0].get<double>() + kSlackMm &&
          b[1] >= lo[1].get<double>() - kSlackMm && b[3] <= hi[1].get<double>() + kSlackMm)
        ++hits, ++found[k];
    }
    outside += hits == 0;
    ambiguous += hits > 1;
  }
  std::size_t lost = 0, merged_or_split = 0;
  for (int f : found) lost += f == 0, merged_or_split += f > 1;
  std::vector<double> latency, plan_ms, rss;
  for (const auto& [seq, e] : planned) {
    latency.push_back(e.at("latency_ms").get<double>());
    plan_ms.push_back(e.at("ms").get<double>());
    rss.push_back(e.at("rss_mb").get<double>());
  }
  const std::size_t window = std::min<std::size_t>(20, rss.size());
  auto meanOf = [](auto b, auto e) { return e == b ? 0.0 : std::accumulate(b, e, 0.0) / static_cast<double>(e - b); };
  fmt::print("true parts {}, completed {}, planned {}, failed {}\n", parts.size(), completed.size(), planned.size(), failed);
  fmt::print("lost {}, found more than once {}, outside every true part {}, in two true parts {} (merged)\n", lost,
             merged_or_split, outside, ambiguous);
  fmt::print(
      "latency ms (last profile to tool path written): p50 {:.1f}, p99 {:.1f}, max {:.1f}; plan ms p50 {:.1f}, p99 {:.1f}\n",
      percentile(latency, 0.5), percentile(latency, 0.99),
      latency.empty() ? 0 : *std::max_element(latency.begin(), latency.end()), percentile(plan_ms, 0.5),
      percentile(plan_ms, 0.99));
  fmt::print("resident MB: first {} parts {:.1f}, last {} parts {:.1f}, max {:.1f}; peak (getrusage) {} MB\n", window,
             meanOf(rss.begin(), rss.begin() + static_cast<std::ptrdiff_t>(window)), window,
             meanOf(rss.end() - static_cast<std::ptrdiff_t>(window), rss.end()),
             rss.empty() ? 0 : *std::max_element(rss.begin(), rss.end()), finished.value("peak_rss_mb", json(0)).dump());
  if (!finished.is_null())
    fmt::print("frames {}, dropped {} in {} jumps, garbled {}, debris {}, splits {}\n", finished.value("frames", 0),
               finished.value("dropped_frames", 0), finished.value("frame_jumps", 0), finished.value("garbled", 0),
               finished.value("debris", 0), finished.value("splits", 0));
  const bool ok = lost == 0 && merged_or_split == 0 && outside == 0 && ambiguous == 0 && failed == 0 &&
                  planned.size() == parts.size() && completed.size() == parts.size();
  fmt::print("{}\n", ok ? "OK: every part planned exactly once" : "FAILED");
  return ok ? 0 : 1;
}
