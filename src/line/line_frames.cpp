// Profile frames on the wire and across sensors: the binary frame format (encodeFrame,
// FrameDecoder, which reads CSV lines too) and the merge of a rig's frames by counter (FrameMerger).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "spraypath/bytes.hpp"
#include "spraypath/error.hpp"
#include "spraypath/line.hpp"

namespace spraypath {

namespace {
constexpr std::string_view kMagic = "SPF1";
constexpr std::size_t kHeader = 24;
constexpr std::uint32_t kMaxSamples = 1'000'000;
}  // namespace

std::string encodeFrame(const ProfileFrame& f) {
  if (f.samples.size() > kMaxSamples) throw Error(ErrorKind::usage, "a binary frame holds at most 1,000,000 samples");
  std::string out(kMagic);
  const bool swap = !detail::kHostLittle;
  detail::store(out, static_cast<std::int64_t>(f.counter), swap);
  detail::store(out, f.encoder_mm ? *f.encoder_mm : std::numeric_limits<double>::quiet_NaN(), swap);
  detail::store(out, static_cast<std::uint32_t>(f.samples.size()), swap);
  for (const auto& s : f.samples)
    detail::store(out, static_cast<float>(s.x()), swap), detail::store(out, static_cast<float>(s.y()), swap);
  return out;
}

std::vector<ProfileFrame> FrameDecoder::feed(std::string_view bytes) {
  buffer_.append(bytes);
  std::vector<ProfileFrame> out;
  std::size_t at = 0;
  if (format_ == Format::csv) {
    for (std::size_t nl; (nl = buffer_.find('\n', at)) != std::string::npos; at = nl + 1) {
      ProfileSample s;
      const ProfileLine kind = parseProfileLine(std::string_view(buffer_).substr(at, nl - at), s);
      if (kind == ProfileLine::garbled) garbled_ += first_line_ ? 0 : 1;  // a first non-numeric line is the header
      if (kind != ProfileLine::blank) first_line_ = false;
      if (kind != ProfileLine::sample) continue;
      if (current_ && current_->counter != s.frame) out.push_back(std::move(*current_)), current_.reset();
      if (!current_) current_ = ProfileFrame{s.frame, std::nullopt, {}};
      current_->samples.emplace_back(s.x, s.z);
    }
  } else {
    const bool swap = !detail::kHostLittle;
    while (buffer_.size() - at >= kHeader) {
      if (std::string_view(buffer_).substr(at, 4) != kMagic) {  // damaged: skip to the next magic
        if (!resyncing_) ++garbled_, resyncing_ = true;
        ++at;
        continue;
      }
      const char* p = buffer_.data() + at + 4;
      const auto n = detail::load<std::uint32_t>(p + 16, swap);
      if (n > kMaxSamples) {
        if (!resyncing_) ++garbled_, resyncing_ = true;
        ++at;
        continue;
      }
      if (buffer_.size() - at < kHeader + 8 * static_cast<std::size_t>(n)) break;  // wait for the rest
      resyncing_ = false;
      ProfileFrame f;
      f.counter = detail::load<std::int64_t>(p, swap);
      const double enc = detail::load<double>(p + 8, swap);
      if (std::isfinite(enc)) f.encoder_mm = enc;
      f.samples.reserve(n);
      for (std::uint32_t i = 0; i < n; ++i) {
        const char* q = buffer_.data() + at + kHeader + 8 * i;
        f.samples.emplace_back(detail::load<float>(q, swap), detail::load<float>(q + 4, swap));
      }
      out.push_back(std::move(f));
      at += kHeader + 8 * static_cast<std::size_t>(n);
    }
  }
  buffer_.erase(0, at);
  return out;
}

std::vector<ProfileFrame> FrameDecoder::finish() {
  std::vector<ProfileFrame> out;
  if (format_ == Format::csv && !buffer_.empty()) out = feed("\n");  // a last line without a newline
  if (current_) out.push_back(std::move(*current_)), current_.reset();
  if (!buffer_.empty()) ++garbled_, buffer_.clear();
  return out;
}

FrameMerger::FrameMerger(std::size_t sensors) : state_(sensors, State::waiting), last_(sensors), held_(sensors, 0) {
  if (sensors == 0) throw Error(ErrorKind::usage, "line: a frame merger needs at least one sensor");
}

bool FrameMerger::add(std::size_t k, ProfileFrame frame) {
  const bool was_lost = state_[k] == State::lost;
  if (was_lost) state_[k] = State::waiting;
  if ((last_[k] && frame.counter <= *last_[k]) || (passed_ && frame.counter <= *passed_)) {
    ++stale_;  // repeated, or after the merge went on without it
    last_[k] = std::max(last_[k].value_or(frame.counter), frame.counter);
    return was_lost;
  }
  last_[k] = frame.counter;
  auto at =
      std::lower_bound(frames_.begin(), frames_.end(), frame.counter, [](const auto& e, std::int64_t c) { return e.first < c; });
  if (at == frames_.end() || at->first != frame.counter) {
    RigFrame r;
    r.counter = frame.counter;
    r.samples.resize(state_.size());
    at = frames_.insert(at, {frame.counter, std::move(r)});
  }
  RigFrame& r = at->second;
  if (!r.encoder_mm) r.encoder_mm = frame.encoder_mm;
  r.samples[k] = std::move(frame.samples);
  ++held_[k];
  return was_lost;
}

void FrameMerger::end(std::size_t k) { state_[k] = State::ended; }
void FrameMerger::lose(std::size_t k) {
  if (state_[k] == State::waiting) state_[k] = State::lost;
}

bool FrameMerger::starving(std::size_t k) const { return state_[k] == State::waiting && held_[k] == 0; }

std::vector<RigFrame> FrameMerger::take(std::int64_t up_to) {
  std::vector<RigFrame> out;
  std::size_t n = 0;
  while (n < frames_.size() && frames_[n].first <= up_to) ++n;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < state_.size(); ++k) held_[k] -= frames_[i].second.samples[k] ? 1 : 0;
    out.push_back(std::move(frames_[i].second));
  }
  frames_.erase(frames_.begin(), frames_.begin() + static_cast<std::ptrdiff_t>(n));
  if (!out.empty()) passed_ = out.back().counter;
  return out;
}

std::vector<RigFrame> FrameMerger::ready() {
  std::optional<std::int64_t> up_to;
  for (std::size_t k = 0; k < state_.size(); ++k) {
    if (state_[k] != State::waiting) continue;
    if (!last_[k]) return {};  // it has not sent yet
    up_to = std::min(up_to.value_or(*last_[k]), *last_[k]);
  }
  if (!up_to) return finish();  // nobody to wait for
  return take(*up_to);
}

std::vector<RigFrame> FrameMerger::finish() { return take(std::numeric_limits<std::int64_t>::max()); }

}  // namespace spraypath
