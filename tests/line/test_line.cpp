// Line mode's part separation against streams rasterised from known shapes: gaps along the belt,
// parts side by side, a U that joins, dropped and repeated frames, over-long parts, the side edge,
// debris, encoder positions.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <functional>
#include <random>
#include <set>

#include "spraypath/error.hpp"
#include "spraypath/line.hpp"
#include "spraypath/plan.hpp"
#include "spraypath/preprocess.hpp"
#include "spraypath/synth.hpp"

namespace sp = spraypath;

namespace {
constexpr double kH = 600;  // sensor height

// A shape on the belt: inside(x, y) and its height.
struct Shape {
  std::function<bool(double, double)> inside;
  double height = 20;
};
Shape box(double x0, double x1, double y0, double y1, double h = 20) {
  return {[=](double x, double y) { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }, h};
}

// Frame c sees y = c mm; samples every 1 mm across [-400, 400].
std::vector<Eigen::Vector2d> frame(const std::vector<Shape>& shapes, double y) {
  std::vector<Eigen::Vector2d> s;
  for (int i = -400; i <= 400; ++i) {
    double h = 0;
    for (const auto& sh : shapes)
      if (sh.inside(i, y)) h = std::max(h, sh.height);
    s.emplace_back(i, kH - h);
  }
  return s;
}
std::size_t truthCount(const Shape& sh, std::int64_t frames) {
  std::size_t n = 0;
  for (std::int64_t c = 0; c < frames; ++c)
    for (int i = -400; i <= 400; ++i) n += sh.inside(i, static_cast<double>(c));
  return n;
}
sp::LineOptions options() {
  sp::LineOptions o;
  o.scan.sensor_height_mm = kH;
  o.scan.pitch_mm_per_frame = 1;
  o.gap_mm = 20;
  o.side_gap_mm = 20;
  return o;
}
struct Streamed {
  std::vector<sp::LinePart> parts;
  std::vector<std::int64_t> emitted_at;  // frame whose push returned each part
  sp::LineStats stats;
};
Streamed stream(const std::vector<Shape>& shapes, std::int64_t frames, const sp::LineOptions& o,
                const std::function<bool(std::int64_t)>& skip = {}) {
  sp::LineSeparator sep(o);
  Streamed r;
  for (std::int64_t c = 0; c < frames; ++c) {
    if (skip && skip(c)) continue;
    for (auto& p : sep.push(c, frame(shapes, static_cast<double>(c)))) r.parts.push_back(std::move(p)), r.emitted_at.push_back(c);
  }
  for (auto& p : sep.finish()) r.parts.push_back(std::move(p)), r.emitted_at.push_back(frames);
  r.stats = sep.stats();
  EXPECT_EQ(sep.openParts(), 0u);
  return r;
}
}  // namespace

TEST(Line, SeparatesPartsAlongAndAcrossTheBelt) {
  const std::vector<Shape> shapes{box(-300, 100, 10, 210),
                                  box(-200, 200, 260, 400),  // 50 mm apart along the belt
                                  box(-350, -50, 450, 600),
                                  box(10, 350, 470, 620),  // side by side, 60 mm apart
                                  {[](double x, double y) { return std::hypot(x - 0, y - 760) < 90; }, 35}};
  const Streamed r = stream(shapes, 900, options());
  ASSERT_EQ(r.parts.size(), 5u);
  // Completion order follows the belt; each part holds exactly its shape's samples.
  const std::vector<std::size_t> order{0, 1, 2, 3, 4};
  for (std::size_t k = 0; k < r.parts.size(); ++k) {
    const auto& p = r.parts[k];
    EXPECT_EQ(p.sequence, k + 1);
    EXPECT_EQ(p.cloud.size(), truthCount(shapes[order[k]], 900)) << k;
    EXPECT_FALSE(p.touches_side || p.split) << k;
  }
  EXPECT_NEAR(r.parts[0].min.x(), -300, 1e-6);
  EXPECT_NEAR(r.parts[0].max.y(), 210, 1e-6);
  EXPECT_EQ(r.parts[0].first_frame, 10);
  EXPECT_EQ(r.parts[0].last_frame, 210);
  // Handed out as soon as the sensor has seen the belt right across it for end_on_belt_mm (1
  // frame), not the gap: y_last + 1 frame; without that evidence, y_last + gap + 1 frame.
  EXPECT_EQ(r.emitted_at[0], 210 + 1);
  sp::LineOptions wait = options();
  wait.end_on_belt_mm = 0;
  EXPECT_EQ(stream(shapes, 900, wait).emitted_at[0], 210 + 21);
  EXPECT_EQ(r.stats.parts, 5u);
  EXPECT_EQ(r.stats.debris, 0u);
}

TEST(Line, APartEndsOnBeltSeenRightAcrossItNotThroughAHoleOrInAShadow) {
  // A plate with a hole: belt shows through the hole, but not right across the plate: one part.
  const std::vector<Shape> plate{
      {[](double x, double y) { return x >= -200 && x <= 200 && y >= 10 && y <= 300 && std::hypot(x, y - 150) > 40; }, 20}};
  Streamed r = stream(plate, 400, options());
  ASSERT_EQ(r.parts.size(), 1u);
  EXPECT_EQ(r.emitted_at[0], 301);
  // Two pieces 6 mm apart along the belt, the belt seen between them: two parts (one with the
  // gap alone).
  const std::vector<Shape> pieces{box(-200, 200, 10, 200), box(-150, 150, 207, 300)};
  EXPECT_EQ(stream(pieces, 400, options()).parts.size(), 2u);
  sp::LineOptions wait = options();
  wait.end_on_belt_mm = 0;
  EXPECT_EQ(stream(pieces, 400, wait).parts.size(), 1u);
  // One frame of belt right across (frame 201) is evidence enough: no material lies in that slice.
  const std::vector<Shape> close_pieces{box(-200, 200, 10, 200), box(-150, 150, 202, 300)};
  EXPECT_EQ(stream(close_pieces, 400, options()).parts.size(), 2u);
  // A shadow behind the part (no returns for 8 mm): no evidence until the belt shows again.
  sp::LineSeparator sep(options());
  std::int64_t at = -1;
  for (std::int64_t c = 0; c < 400 && at < 0; ++c) {
    auto f = frame(plate, static_cast<double>(c));
    if (c > 300 && c <= 308)
      for (auto& x : f)
        if (std::abs(x.x()) <= 220) x.y() = std::numeric_limits<double>::quiet_NaN();
    if (!sep.push(c, f).empty()) at = c;
  }
  EXPECT_EQ(at, 309);
}

TEST(Line, AUShapedPartIsOnePart) {
  // Two arms that meet only at the far end: two groups at first, joined when the base arrives.
  const std::vector<Shape> shapes{{[](double x, double y) {
                                     const bool arms = y >= 0 && y <= 300 && ((x >= -200 && x <= -100) || (x >= 100 && x <= 200));
                                     const bool base = y > 300 && y <= 380 && x >= -200 && x <= 200;
                                     return arms || base;
                                   },
                                   20}};
  const Streamed r = stream(shapes, 450, options());
  ASSERT_EQ(r.parts.size(), 1u);
  EXPECT_EQ(r.parts[0].cloud.size(), truthCount(shapes[0], 450));
}

// The track events of a U (two arms, joined at the base) and a speck of debris: every track that
// starts ends once, as the completed part, joined into it, or as debris.
TEST(Line, TrackEventsStartJoinAndDrop) {
  const std::vector<Shape> shapes{{[](double x, double y) {
                                     const bool arms = y >= 0 && y <= 300 && ((x >= -200 && x <= -100) || (x >= 100 && x <= 200));
                                     const bool base = y > 300 && y <= 380 && x >= -200 && x <= 200;
                                     return arms || base;
                                   },
                                   20},
                                  box(300, 305, 100, 104)};
  sp::LineOptions o = options();
  o.index_block_points = 5000;  // the arms are indexed in blocks while scanned, then joined
  sp::LineSeparator sep(o);
  std::vector<sp::LineEvent> ev;
  std::vector<sp::LinePart> parts;
  for (std::int64_t c = 0; c < 450; ++c) {
    for (auto& p : sep.push(c, frame(shapes, static_cast<double>(c)))) parts.push_back(std::move(p));
    ev.insert(ev.end(), sep.events().begin(), sep.events().end());
    if (c == 200) {
      const auto open = sep.openTracks();
      ASSERT_EQ(open.size(), 2u);  // the arms; the speck already ended
      EXPECT_EQ(open[0].second, truthCount(box(-200, -100, 0, 200), 201));
    }
  }
  ASSERT_EQ(parts.size(), 1u);
  std::vector<std::uint64_t> started;
  std::size_t joined = 0, debris = 0;
  for (const auto& e : ev) {
    if (e.kind == sp::LineEvent::Kind::started) {  // an arm of 101 points a frame holds 200 in its second
      started.push_back(e.track);
      EXPECT_EQ(e.frame, 1);
      EXPECT_EQ(e.points, 202u);
    }
    if (e.kind == sp::LineEvent::Kind::joined) {
      ++joined;
      EXPECT_EQ(e.into, parts[0].track);
      EXPECT_EQ(e.frame, 301);
    }
    if (e.kind == sp::LineEvent::Kind::debris) {
      ++debris;
      EXPECT_EQ(e.points, 30u);
    }
  }
  EXPECT_EQ(started.size(), 2u);  // the arms; the speck of 30 points never holds min_points
  EXPECT_EQ(joined, 1u);
  EXPECT_EQ(debris, 1u);
  EXPECT_EQ(sep.openTracks().size(), 0u);
  // Two tracks of blocks joined: their rows merged in belt order and the work found again on them,
  // which answers as plan()'s own work on the joined cloud.
  ASSERT_TRUE(parts[0].neighbours.has_value());
  parts[0].neighbours->finish(parts[0].cloud.points);
  ASSERT_TRUE(parts[0].neighbours->usableFor(parts[0].cloud.points)) << parts[0].neighbours->abandoned();
  {
    const sp::KdTree brute(parts[0].cloud.points);
    const double s = sp::medianSpacing(brute);
    ASSERT_EQ(parts[0].neighbours->medianSpacing(), s);
    EXPECT_EQ(parts[0].neighbours->inliers(4 * s, 4), sp::radiusInliers(parts[0].cloud, brute, {4 * s, 4}));
  }
  // The blocks built before and after the join index the joined cloud: the same neighbours as brute force.
  const auto& pts = parts[0].cloud.points;
  EXPECT_GE(parts[0].index_blocks.size(), 4u);
  const sp::KdTree tree(pts, std::move(parts[0].index_blocks));
  std::uint32_t idx[8];
  float d2[8];
  for (std::size_t q = 0; q < pts.size(); q += 997) {
    ASSERT_EQ(tree.knn(pts[q], 8, idx, d2), 8u);
    std::vector<float> all;
    for (const auto& p : pts) all.push_back((p - pts[q]).squaredNorm());
    std::partial_sort(all.begin(), all.begin() + 8, all.end());
    for (int j = 0; j < 8; ++j) ASSERT_FLOAT_EQ(d2[j], all[static_cast<std::size_t>(j)]) << q;
  }
}

TEST(Line, DroppedFramesKeepPositionsAndRepeatedFramesAreIgnored) {
  const std::vector<Shape> shapes{box(-100, 100, 50, 250)};
  const Streamed r = stream(shapes, 320, options(), [](std::int64_t c) { return c >= 120 && c < 130; });
  ASSERT_EQ(r.parts.size(), 1u);
  EXPECT_EQ(r.stats.dropped_frames, 10u);
  EXPECT_EQ(r.stats.frame_jumps, 1u);
  for (const auto& p : r.parts[0].cloud.points) {
    EXPECT_TRUE(p.y() < 120 || p.y() >= 130) << p.y();  // y from the counter, not from frames received
  }
  // One part, the gap named with its belt range (the frames either side: 119 and 130 at 1 mm).
  const sp::Diagnostic* gap = sp::findDiagnostic(r.parts[0].diagnostics, sp::DiagnosticCode::frames_missing_in_part);
  ASSERT_NE(gap, nullptr);
  EXPECT_EQ(gap->figures.at("frames"), 10.0);
  EXPECT_NEAR(gap->figures.at("from_mm"), 119 * options().scan.framePitch(), 1e-9);
  EXPECT_NEAR(gap->figures.at("to_mm"), 130 * options().scan.framePitch(), 1e-9);
  // Frames lost on the belt between two parts, or before the first, are no part's.
  const std::vector<Shape> two{box(-100, 100, 50, 150), box(-100, 100, 220, 300)};
  const Streamed apart = stream(two, 360, options(), [](std::int64_t c) { return (c >= 170 && c < 180) || (c >= 10 && c < 20); });
  ASSERT_EQ(apart.parts.size(), 2u) << "a gap where the belt was seen still separates parts";
  for (const auto& p : apart.parts)
    EXPECT_EQ(sp::findDiagnostic(p.diagnostics, sp::DiagnosticCode::frames_missing_in_part), nullptr);
  EXPECT_EQ(apart.stats.frame_jumps, 2u);
  sp::LineSeparator sep(options());
  (void)sep.push(5, frame(shapes, 5));
  EXPECT_TRUE(sep.push(5, frame(shapes, 5)).empty());
  EXPECT_TRUE(sep.push(3, frame(shapes, 3)).empty());
  EXPECT_EQ(sep.stats().stale_frames, 2u);
}

TEST(Line, OverLongPartsAreSplitWithAWarning) {
  const std::vector<Shape> shapes{box(-100, 100, 0, 1199)};
  sp::LineOptions o = options();
  o.max_length_mm = 500;
  const Streamed r = stream(shapes, 1300, o);
  ASSERT_EQ(r.parts.size(), 3u);
  std::size_t total = 0;
  for (const auto& p : r.parts) total += p.cloud.size();
  EXPECT_EQ(total, truthCount(shapes[0], 1300));  // nothing lost, nothing twice
  EXPECT_TRUE(r.parts[0].split && r.parts[1].split && !r.parts[2].split);
  EXPECT_TRUE(r.parts[1].continued && r.parts[2].continued);
  EXPECT_EQ(sp::countDiagnostics(r.parts[0].diagnostics, sp::DiagnosticCode::part_cut_at_max_length), 1u);
  EXPECT_EQ(sp::countDiagnostics(r.parts[1].diagnostics, sp::DiagnosticCode::part_continued), 1u);
  EXPECT_EQ(r.stats.splits, 2u);
}

TEST(Line, SideEdgeDebrisAndBadSamples) {
  const std::vector<Shape> shapes{box(-400, -250, 10, 200), box(0, 4, 300, 304)};  // at the edge; a 5 × 5 chip
  const Streamed r = stream(shapes, 400, options());
  ASSERT_EQ(r.parts.size(), 1u);
  EXPECT_TRUE(r.parts[0].touches_side);
  const sp::Diagnostic* side = sp::findDiagnostic(r.parts[0].diagnostics, sp::DiagnosticCode::part_at_scan_side);
  ASSERT_NE(side, nullptr);
  EXPECT_EQ(side->figures.at("min_x_mm"), r.parts[0].min.x());
  EXPECT_EQ(r.stats.debris, 1u);
  sp::LineSeparator sep(options());
  (void)sep.push(0, {{0, std::nan("")}, {1, -5}, {2, kH}});
  EXPECT_EQ(sep.stats().no_return, 2u);
  EXPECT_EQ(sep.stats().belt_points, 1u);
}

TEST(Line, EncoderPositionsReplaceTheCounter) {
  sp::LineSeparator sep(options());
  const std::vector<Shape> shapes{box(-50, 50, 0, 1000)};
  for (std::int64_t c = 0; c < 40; ++c) (void)sep.push(c, frame(shapes, 10), 2.5 * static_cast<double>(c));
  const auto parts = sep.finish();
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_NEAR(parts[0].max.y(), 2.5 * 39, 1e-4);
  sp::LineOptions bad = options();
  bad.gap_mm = 0;
  EXPECT_THROW(sp::LineSeparator{bad}, sp::Error);
}

namespace {
// Separates stream `s` (of options `so`) and checks that every true part comes out whole, once:
// as many parts as there are, each found part within exactly one true part's box grown by
// `slack_mm` (a part split in two is found twice, two merged lie in neither's box), and the frames
// the sensor never sent named by exactly the parts they fall inside, with their count.
void expectEveryPartWhole(const sp::LineStreamOptions& so, const sp::LineStream& s, double slack_mm) {
  sp::LineOptions o = options();
  o.scan = s.scan;
  o.side_gap_mm = 20;
  o.gap_mm = 20;
  sp::LineSeparator sep(o);
  std::vector<sp::LinePart> parts;
  std::vector<Eigen::Vector2d> frame_samples;
  for (std::size_t i = 0; i < s.profiles.size();) {
    const std::int64_t c = s.profiles[i].frame;
    frame_samples.clear();
    for (; i < s.profiles.size() && s.profiles[i].frame == c; ++i) frame_samples.emplace_back(s.profiles[i].x, s.profiles[i].z);
    for (auto& p : sep.push(c, frame_samples)) parts.push_back(std::move(p));
  }
  for (auto& p : sep.finish()) parts.push_back(std::move(p));
  std::size_t dropped = 0;
  for (const auto& [from, to] : s.dropped_frames) dropped += static_cast<std::size_t>(to - from);
  EXPECT_EQ(sep.stats().dropped_frames, dropped);
  ASSERT_EQ(parts.size(), s.parts.size()) << "parts lost, split or merged";
  std::vector<int> found(s.parts.size(), 0);
  std::size_t spanned = 0;
  for (const auto& p : parts) {
    int hits = 0;
    for (std::size_t k = 0; k < s.parts.size(); ++k) {
      const auto& t = s.parts[k];
      if (p.min.x() >= t.min.x() - slack_mm && p.max.x() <= t.max.x() + slack_mm && p.min.y() >= t.min.y() - slack_mm &&
          p.max.y() <= t.max.y() + slack_mm)
        ++hits, ++found[k];
    }
    EXPECT_EQ(hits, 1) << "part " << p.sequence << " over " << p.min.transpose() << " to " << p.max.transpose();
    EXPECT_FALSE(p.touches_side) << p.sequence;
    double inside = 0;  // the frames dropped inside its belt range
    for (const auto& [from, to] : s.dropped_frames) {
      const double y0 = static_cast<double>(from) * so.pitch_mm, y1 = static_cast<double>(to - 1) * so.pitch_mm;
      if (p.min.y() < y0 - so.pitch_mm && p.max.y() > y1 + so.pitch_mm) inside += static_cast<double>(to - from);
    }
    const sp::Diagnostic* gap = sp::findDiagnostic(p.diagnostics, sp::DiagnosticCode::frames_missing_in_part);
    EXPECT_EQ(gap != nullptr, inside > 0) << "part " << p.sequence << " over " << p.min.y() << "-" << p.max.y() << " mm";
    if (gap) {
      EXPECT_EQ(gap->figures.at("frames"), inside) << "part " << p.sequence;
    }
    spanned += inside > 0 ? 1 : 0;
  }
  EXPECT_GE(spanned, 1u) << "the seed must drop frames inside a part";
  for (std::size_t k = 0; k < found.size(); ++k) EXPECT_EQ(found[k], 1) << s.parts[k].name << " " << k;
}
}  // namespace

TEST(Line, RecoversEveryPartOfAMixedSyntheticStream) {
  sp::LineStreamOptions so;
  so.parts = 10;
  so.pitch_mm = 2;  // keeps the test quick; the separator does not care
  so.side_by_side = 0.35;
  so.seed = 4;
  so.dropped_frames = {{300, 306}};
  const sp::LineStream s = sp::synthesizeLine(so);
  ASSERT_EQ(s.parts.size(), 10u);
  std::size_t beside = 0;
  for (std::size_t k = 1; k < s.parts.size(); ++k) beside += std::abs(s.parts[k].min.y() - s.parts[k - 1].min.y()) < 1e-6;
  ASSERT_GE(beside, 1u) << "the seed must place two parts side by side";
  expectEveryPartWhole(so, s, 2);
}

// Issue 35, item 2: the same with what a real sensor sends: 0.5 % realistic outliers (reflections
// in the air round the parts, mixed pixels off the rims, specular blobs on the belt) and a dropout
// of 3-10 frames inside a third of the parts, 30 % of them side by side.
TEST(Line, RecoversEveryPartOfARealisticStream) {
  sp::LineStreamOptions so;
  so.parts = 10;
  so.pitch_mm = 2;
  so.side_by_side = 0.3;
  so.seed = 4;
  so.air_outliers = 0.005;
  so.dropout_parts = 0.3;
  const sp::LineStream s = sp::synthesizeLine(so);
  ASSERT_GE(s.dropped_frames.size(), 2u) << "the seed must give dropouts";
  // The outliers round a part (reflections within 50 mm, mixed pixels off its rims) travel with it.
  expectEveryPartWhole(so, s, 55);
}

TEST(FrameDecoder, BinaryFramesInAnyChunkingWithGarbageBetween) {
  std::vector<sp::ProfileFrame> frames;
  for (int c = 0; c < 20; ++c) {
    sp::ProfileFrame f{c * 3, c % 2 ? std::optional<double>(0.5 * c) : std::nullopt, {}};
    for (int i = 0; i < c; ++i) f.samples.emplace_back(i - 0.25, 600 - i * 0.5);
    frames.push_back(f);
  }
  std::string stream;
  for (int c = 0; c < 20; ++c) {
    stream += sp::encodeFrame(frames[c]);
    if (c == 7) stream += "garbage!SPF";  // damage between frames 7 and 8
  }
  for (std::size_t chunk : {1u, 7u, 64u, 100000u}) {
    sp::FrameDecoder d(sp::FrameDecoder::Format::binary);
    std::vector<sp::ProfileFrame> got;
    for (std::size_t at = 0; at < stream.size(); at += chunk)
      for (auto& f : d.feed(std::string_view(stream).substr(at, chunk))) got.push_back(std::move(f));
    for (auto& f : d.finish()) got.push_back(std::move(f));
    ASSERT_EQ(got.size(), frames.size()) << "chunk " << chunk;
    EXPECT_EQ(d.garbled(), 1u);
    for (std::size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(got[k].counter, frames[k].counter);
      EXPECT_EQ(got[k].encoder_mm, frames[k].encoder_mm);
      ASSERT_EQ(got[k].samples.size(), frames[k].samples.size());
      for (std::size_t i = 0; i < got[k].samples.size(); ++i) EXPECT_EQ(got[k].samples[i], frames[k].samples[i]);
    }
  }
  sp::FrameDecoder d(sp::FrameDecoder::Format::binary);
  (void)d.feed(sp::encodeFrame(frames[5]).substr(0, 30));  // cut off mid-frame
  EXPECT_TRUE(d.finish().empty());
  EXPECT_EQ(d.garbled(), 1u);
}

TEST(FrameDecoder, CsvFramesEndWhereTheCounterChanges) {
  const std::string text = "frame,x,z\n0,1,600\n0,2,599.5\n# comment\n1,1,nan\nnot a sample\n1,2,598\n2,1,597";
  for (std::size_t chunk : {1u, 5u, 1000u}) {
    sp::FrameDecoder d(sp::FrameDecoder::Format::csv);
    std::vector<sp::ProfileFrame> got;
    for (std::size_t at = 0; at < text.size(); at += chunk)
      for (auto& f : d.feed(std::string_view(text).substr(at, chunk))) got.push_back(std::move(f));
    ASSERT_EQ(got.size(), 1u) << "frame 1 ends with the first complete line of frame 2, which has no newline yet";
    for (auto& f : d.finish()) got.push_back(std::move(f));
    ASSERT_EQ(got.size(), 3u);
    EXPECT_EQ(got[0].samples.size(), 2u);
    EXPECT_TRUE(std::isnan(got[1].samples[0].y()));
    EXPECT_EQ(got[1].samples.size(), 2u);
    EXPECT_EQ(got[2].counter, 2);
    EXPECT_EQ(d.garbled(), 1u) << "the header is not garbled, 'not a sample' is";
  }
}

// Neighbourhoods found while each part was scanned: the plan of every part is the plan without
// them, to the waypoint, on a stream with reflections in the air above the parts; the work left at
// a part's end is a sliver.
// Three parts at 2 mm pitch with reflections in the air round them, and `noise` more range
// noise (sigma, mm), separated with the work done while scanning.
std::vector<sp::LinePart> scannedWithReflections(double noise = 0) {
  sp::LineStreamOptions so;
  so.parts = 3;
  so.pitch_mm = 2;
  so.side_by_side = 0;
  so.names = {"door", "holes", "lshape"};
  so.seed = 9;
  const sp::LineStream s = sp::synthesizeLine(so);
  sp::LineOptions o = options();
  o.scan = s.scan;
  o.index_block_points = 8192;
  sp::LineSeparator sep(o);
  std::vector<sp::LinePart> parts;
  std::vector<Eigen::Vector2d> samples;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, noise > 0 ? noise : 1);
  for (std::size_t i = 0; i < s.profiles.size();) {
    const std::int64_t c = s.profiles[i].frame;
    samples.clear();
    for (; i < s.profiles.size() && s.profiles[i].frame == c; ++i) samples.emplace_back(s.profiles[i].x, s.profiles[i].z);
    for (auto& sample : samples)  // a reflection 40–140 mm above whatever the sample sees, now and then
      if (sample.y() < kH - 5 && u(rng) < 0.004) sample.y() -= 40 + 100 * u(rng);
    if (noise > 0)
      for (auto& sample : samples) sample.y() += g(rng);
    for (auto& p : sep.push(c, samples)) parts.push_back(std::move(p));
  }
  for (auto& p : sep.finish()) parts.push_back(std::move(p));
  return parts;
}

TEST(Line, NeighbourhoodsFoundWhileScanningPlanAsWithout) {
  std::vector<sp::LinePart> parts = scannedWithReflections();
  ASSERT_EQ(parts.size(), 3u);
  for (auto& p : parts) {
    ASSERT_TRUE(p.neighbours.has_value());
    const std::size_t left = p.neighbours->pendingPoints();
    EXPECT_LT(left, p.cloud.size() / 20) << "part " << p.sequence << ": " << left << " of " << p.cloud.size() << " left";
    p.neighbours->finish(p.cloud.points);
    ASSERT_TRUE(p.neighbours->usable()) << p.neighbours->abandoned();
    ASSERT_TRUE(p.boundary.has_value());
    p.boundary->finish(p.cloud.points);
    ASSERT_TRUE(p.boundary->usableFor(p.cloud.points)) << p.boundary->abandoned();
    const sp::KdTree tree(p.cloud.points);
    const sp::PlanOptions po;
    const sp::PlanResult with = sp::plan(p.cloud, po, {nullptr, &tree, &*p.neighbours, &*p.boundary});
    const sp::PlanResult without = sp::plan(p.cloud, po, {nullptr, &tree, nullptr});
    // plan() takes the work for the very points it was finished on, not for a copy of them.
    EXPECT_TRUE(p.neighbours->usableFor(p.cloud.points));
    const sp::PointCloud copy = p.cloud;
    EXPECT_FALSE(p.neighbours->usableFor(copy.points));
    auto note = [](const sp::PlanResult& r, sp::StageId stage) {
      const sp::StageReport* row = sp::findStage(r.path.stages, stage);
      return row ? row->note : std::string();
    };
    EXPECT_NE(note(with, sp::StageId::isolated_points).find("while scanning"), std::string::npos);
    EXPECT_NE(note(with, sp::StageId::parts_and_debris).find("while scanning"), std::string::npos);
    EXPECT_NE(note(with, sp::StageId::boundary).find("while scanning"), std::string::npos) << note(with, sp::StageId::boundary);
    EXPECT_EQ(note(without, sp::StageId::isolated_points).find("while scanning"), std::string::npos);
    EXPECT_EQ(note(without, sp::StageId::boundary).find("while scanning"), std::string::npos);
    EXPECT_GT(with.boundary_points, 100u);
    EXPECT_EQ(with.boundary_points, without.boundary_points);
    EXPECT_EQ(with.point_spacing_mm, without.point_spacing_mm);
    const auto dropped = std::find_if(without.diagnostics.begin(), without.diagnostics.end(), [](const sp::Diagnostic& d) {
      return d.code == sp::DiagnosticCode::isolated_points_dropped;
    });
    EXPECT_NE(dropped, without.diagnostics.end()) << "the reflections must be there to drop";
    ASSERT_EQ(with.path.passes.size(), without.path.passes.size());
    for (std::size_t k = 0; k < with.path.passes.size(); ++k) {
      ASSERT_EQ(with.path.passes[k].waypoints.size(), without.path.passes[k].waypoints.size());
      for (std::size_t w = 0; w < with.path.passes[k].waypoints.size(); ++w)
        ASSERT_EQ(with.path.passes[k].waypoints[w].position, without.path.passes[k].waypoints[w].position);
    }
  }
}

namespace {
// The parts of a synthetic stream as a separator with options `o` hands them out; the tracks its
// events name into `tracks` when given.
std::vector<sp::LinePart> separateStream(const sp::LineStream& s, const sp::LineOptions& o,
                                         std::set<std::uint64_t>* tracks = nullptr) {
  sp::LineSeparator sep(o);
  std::vector<sp::LinePart> parts;
  std::vector<Eigen::Vector2d> samples;
  auto note = [&] {
    if (tracks)
      for (const auto& e : sep.events()) tracks->insert(e.track);
  };
  for (std::size_t i = 0; i < s.profiles.size();) {
    const std::int64_t c = s.profiles[i].frame;
    samples.clear();
    for (; i < s.profiles.size() && s.profiles[i].frame == c; ++i) samples.emplace_back(s.profiles[i].x, s.profiles[i].z);
    for (auto& p : sep.push(c, samples)) parts.push_back(std::move(p));
    note();
  }
  for (auto& p : sep.finish()) parts.push_back(std::move(p));
  note();
  return parts;
}
}  // namespace

// Issue 35, item 1: a sensor dropout inside a part is a hole in its scan, not a cut. Three parts
// with a dropout of 3-10 frames across each, separated as the line does and planned with their scan
// gaps: one piece each, with the edge passes of the same stream scanned without the dropouts (a
// closed pass round each rim, none along the gap) and its surface passes, none cut at the gap. Planned
// without its gaps, each part is cut in two there.
TEST(Line, ADropoutInsideAPartIsAScanHoleNotACut) {
  sp::LineStreamOptions so;
  so.parts = 3;
  so.pitch_mm = 2;
  so.side_by_side = 0;
  so.names = {"door", "curved", "holes"};
  so.seed = 11;
  auto separated = [&](const sp::LineStreamOptions& opts) {
    const sp::LineStream s = sp::synthesizeLine(opts);
    sp::LineOptions o = options();
    o.scan = s.scan;
    return separateStream(s, o);
  };
  const std::vector<sp::LinePart> whole = separated(so);
  so.dropout_parts = 1;
  std::vector<sp::LinePart> holed = separated(so);
  ASSERT_EQ(whole.size(), 3u);
  ASSERT_EQ(holed.size(), 3u);
  auto edgePasses = [](const sp::PlanResult& r) {
    std::vector<bool> closed;
    for (const auto& pass : r.path.passes)
      if (pass.kind == sp::PassKind::edge) closed.push_back(pass.closed);
    return closed;
  };
  for (std::size_t k = 0; k < holed.size(); ++k) {
    sp::LinePart& p = holed[k];
    ASSERT_EQ(p.scan_gaps.size(), 1u) << "part " << p.sequence;
    EXPECT_NE(sp::findDiagnostic(p.diagnostics, sp::DiagnosticCode::frames_missing_in_part), nullptr);
    sp::PlanOptions po;
    const sp::PlanResult cut = sp::plan(p.cloud, po);
    EXPECT_EQ(cut.pieces, 2u) << "part " << p.sequence << ": without its gap the plan cuts it there";
    po.scan_gaps = p.scan_gaps;
    const sp::PlanResult r = sp::plan(p.cloud, po);
    EXPECT_EQ(r.pieces, 1u) << "part " << p.sequence;
    {  // the work done while scanning holds away from the gap: the same plan
      ASSERT_TRUE(p.neighbours && p.boundary);
      p.neighbours->finish(p.cloud.points);
      p.boundary->finish(p.cloud.points);
      const sp::KdTree tree(p.cloud.points);
      const sp::PlanResult with = sp::plan(p.cloud, po, {nullptr, &tree, &*p.neighbours, &*p.boundary});
      const sp::StageReport* row = sp::findStage(with.path.stages, sp::StageId::boundary);
      ASSERT_NE(row, nullptr);
      EXPECT_NE(row->note.find("while scanning"), std::string::npos) << row->note;
      EXPECT_EQ(with.boundary_points, r.boundary_points) << "part " << p.sequence;
      ASSERT_EQ(with.path.passes.size(), r.path.passes.size());
      for (std::size_t j = 0; j < r.path.passes.size(); ++j) {
        ASSERT_EQ(with.path.passes[j].waypoints.size(), r.path.passes[j].waypoints.size());
        for (std::size_t w = 0; w < r.path.passes[j].waypoints.size(); ++w)
          ASSERT_EQ(with.path.passes[j].waypoints[w].position, r.path.passes[j].waypoints[w].position);
      }
    }
    const sp::PlanResult w = sp::plan(whole[k].cloud, sp::PlanOptions{});
    EXPECT_EQ(edgePasses(r), edgePasses(w)) << "part " << p.sequence << ": the rims, and no pass along the gap";
    auto surfacePasses = [](const sp::PlanResult& res) {
      return std::count_if(res.path.passes.begin(), res.path.passes.end(),
                           [](const sp::Pass& pass) { return pass.kind == sp::PassKind::surface; });
    };
    EXPECT_EQ(surfacePasses(r), surfacePasses(w)) << "part " << p.sequence << ": no pass cut at the gap";
  }
}

// Returns in the air round a part and mixed pixels beside it start tracks of their own a frame or
// two before the part reaches them, and join it: the work done on the part while scanning goes on
// (every part's plan uses it, and is the plan without it to the waypoint), while the tracks that
// joined before holding min_points are accounted for by no event.
TEST(Line, TheWorkDoneWhileScanningSurvivesTracksJoiningAPart) {
  sp::LineStreamOptions so;
  so.parts = 3;
  so.pitch_mm = 2;
  so.side_by_side = 0;
  so.names = {"door", "holes", "lshape"};
  so.seed = 5;
  so.air_outliers = 0.005;
  const sp::LineStream s = sp::synthesizeLine(so);
  sp::LineOptions o = options();
  o.scan = s.scan;
  o.index_block_points = 8192;
  std::set<std::uint64_t> seen;
  std::vector<sp::LinePart> parts = separateStream(s, o, &seen);
  ASSERT_EQ(parts.size(), 3u);
  std::uint64_t tracks = 0;
  for (const auto& p : parts) seen.insert(p.track), tracks = std::max(tracks, p.track);
  for (const auto t : seen) tracks = std::max(tracks, t);
  EXPECT_GE(tracks - seen.size(), 3u) << "the outliers must start tracks that join the parts";
  for (auto& p : parts) {
    ASSERT_TRUE(p.neighbours.has_value() && p.boundary.has_value());
    p.neighbours->finish(p.cloud.points);
    p.boundary->finish(p.cloud.points);
    ASSERT_TRUE(p.neighbours->usableFor(p.cloud.points)) << p.neighbours->abandoned();
    ASSERT_TRUE(p.boundary->usableFor(p.cloud.points)) << p.boundary->abandoned();
    const sp::KdTree tree(p.cloud.points);
    const sp::PlanOptions po;
    const sp::PlanResult with = sp::plan(p.cloud, po, {nullptr, &tree, &*p.neighbours, &*p.boundary});
    const sp::PlanResult without = sp::plan(p.cloud, po, {nullptr, &tree, nullptr});
    for (const auto stage : {sp::StageId::isolated_points, sp::StageId::parts_and_debris, sp::StageId::boundary}) {
      const sp::StageReport* row = sp::findStage(with.path.stages, stage);
      ASSERT_NE(row, nullptr);
      EXPECT_NE(row->note.find("while scanning"), std::string::npos) << row->note;
    }
    EXPECT_EQ(with.boundary_points, without.boundary_points);
    ASSERT_EQ(with.path.passes.size(), without.path.passes.size());
    for (std::size_t k = 0; k < with.path.passes.size(); ++k) {
      ASSERT_EQ(with.path.passes[k].waypoints.size(), without.path.passes[k].waypoints.size());
      for (std::size_t w = 0; w < with.path.passes[k].waypoints.size(); ++w)
        ASSERT_EQ(with.path.passes[k].waypoints[w].position, without.path.passes[k].waypoints[w].position);
    }
  }
}

// Each verdict found while scanning is detectBoundary's on the planned cloud (here the part less
// its reflections, found by the reference radiusInliers) at the spacing measured at the end, and
// at spacings elsewhere in the band; outside it there are none. The range noise is about the
// robust fit's floor, so the floor decides which neighbours a fit keeps.
TEST(Line, BoundaryVerdictsFoundWhileScanningAreThoseOfTheWholeCloud) {
  std::vector<sp::LinePart> parts = scannedWithReflections(0.25);
  ASSERT_EQ(parts.size(), 3u);
  for (auto& p : parts) {
    ASSERT_TRUE(p.boundary.has_value());
    p.boundary->finish(p.cloud.points);
    ASSERT_TRUE(p.boundary->usableFor(p.cloud.points)) << p.boundary->abandoned();
    const sp::KdTree scan_tree(p.cloud.points);
    const double s = sp::medianSpacing(scan_tree);
    const std::vector<bool> keep = sp::radiusInliers(p.cloud, scan_tree, {4 * s, 4});
    std::vector<std::uint32_t> from, thinned;  // the planned points; and also every 97th of those left out
    for (std::uint32_t i = 0; i < keep.size(); ++i)
      if (keep[i]) from.push_back(i);
    for (std::size_t t = 0; t < from.size(); ++t)
      if (t % 97 != 50) thinned.push_back(from[t]);
    ASSERT_LT(from.size(), p.cloud.size()) << "the reflections must be there to drop";
    const sp::BoundaryOptions bo;
    for (const auto& [f, kept] :
         {std::pair{1.0, &from}, std::pair{0.81, &from}, std::pair{1.24, &from}, std::pair{1.0, &thinned}}) {
      const sp::PointCloud planned = sp::select(p.cloud, *kept);
      const sp::KdTree tree(planned.points);
      const std::optional<std::vector<sp::BoundaryVerdict>> known = p.boundary->known(p.cloud.points, s * f, bo, kept);
      ASSERT_TRUE(known.has_value());
      ASSERT_EQ(known->size(), planned.size());
      sp::BoundaryOptions all = bo;
      all.prefilter = false;
      const sp::BoundaryResult truth = sp::detectBoundary(planned, tree, Eigen::Vector3d::UnitZ(), s * f, all);
      std::vector<bool> edge(planned.size(), false);
      for (auto i : truth.indices) edge[i] = true;
      std::size_t edges = 0, interior = 0;
      for (std::size_t t = 0; t < planned.size(); ++t) {
        if ((*known)[t] == sp::BoundaryVerdict::unknown) continue;
        const bool says = (*known)[t] == sp::BoundaryVerdict::edge;
        ASSERT_EQ(says, edge[t]) << "part " << p.sequence << " point " << t << " at spacing ×" << f;
        (says ? edges : interior) += 1;
      }
      // Most of the rim is found while scanning (the last block's rows and the band's unstable
      // fits are left to the end).
      EXPECT_GT(edges, truth.indices.size() / 2) << "part " << p.sequence;
      EXPECT_GT(interior, 100u);
    }
    EXPECT_FALSE(p.boundary->known(p.cloud.points, s * 1.3, bo, &from).has_value());
    sp::BoundaryOptions other = bo;
    other.k = 12;
    EXPECT_FALSE(p.boundary->known(p.cloud.points, s, other, &from).has_value());
    const sp::PointCloud copy = p.cloud;
    EXPECT_FALSE(p.boundary->known(copy.points, s, bo, &from).has_value());
  }
}

namespace {
// A box scanned by the top and two side sensors, each sensor's frames as the line receives them.
sp::SynthScan rigBox() {
  sp::ScannerOptions so;
  so.rig = sp::namedRig("top+sides", kH);
  so.yaw_deg = 17, so.noise_mm = 0.1, so.outliers = 0.005, so.background = true, so.seed = 5;
  return sp::synthesize(sp::makePart("box"), so);
}
std::vector<std::vector<sp::ProfileFrame>> framesOf(const sp::SynthScan& s) {
  std::vector<std::vector<sp::ProfileFrame>> out;
  for (const auto& profiles : s.rig_profiles) {
    auto& frames = out.emplace_back();
    for (const auto& p : profiles) {
      if (frames.empty() || frames.back().counter != p.frame) frames.push_back({p.frame, std::nullopt, {}});
      frames.back().samples.emplace_back(p.x, p.z);
    }
  }
  return out;
}
sp::LineOptions rigOptions() {
  sp::LineOptions o = options();
  o.rig = sp::namedRig("top+sides", kH);
  return o;
}
}  // namespace

TEST(Line, ARigsSensorsMergedByCounterGiveThePartWithItsWalls) {
  const sp::SynthScan s = rigBox();
  const auto frames = framesOf(s);
  // The part's own points per sensor (ground truth), above the belt's tolerance.
  std::vector<std::size_t> truth(3, 0);
  const auto& sensor = s.cloud.scalars.front().values;
  ASSERT_EQ(s.cloud.scalars.front().name, "sensor");
  for (std::size_t i = 0; i < s.cloud.size(); ++i)
    if (s.cloud.labels[i] == static_cast<std::uint8_t>(sp::PointLabel::part) && s.cloud.points[i].z() > 3)
      ++truth[static_cast<std::size_t>(sensor[i])];
  EXPECT_GT(truth[1], 5000u);  // the side sensors see walls
  EXPECT_GT(truth[2], 5000u);
  // Two interleavings of arrival (sensor by sensor, frame by frame) give the same merged frames.
  for (const bool by_sensor : {true, false}) {
    sp::FrameMerger m(3);
    sp::LineSeparator sep(rigOptions());
    std::vector<sp::LinePart> parts;
    auto drain = [&](std::vector<sp::RigFrame> rf) {
      for (const auto& f : rf)
        for (auto& p : sep.push(f)) parts.push_back(std::move(p));
    };
    const std::size_t n = frames[0].size();
    for (const auto& f : frames) ASSERT_EQ(f.size(), n);
    if (by_sensor) {
      for (std::size_t k = 0; k < 3; ++k)
        for (const auto& f : frames[k]) m.add(k, f), drain(m.ready());
    } else {
      for (std::size_t c = 0; c < n; ++c)
        for (std::size_t k = 0; k < 3; ++k) m.add(k, frames[k][c]), drain(m.ready());
    }
    for (std::size_t k = 0; k < 3; ++k) m.end(k);
    drain(m.finish());
    for (auto& p : sep.finish()) parts.push_back(std::move(p));
    ASSERT_EQ(parts.size(), 1u) << "by sensor " << by_sensor;
    const sp::LinePart& p = parts[0];
    ASSERT_EQ(p.cloud.scalars.size(), 1u);
    ASSERT_EQ(p.cloud.scalars[0].values.size(), p.cloud.size());
    std::vector<std::size_t> got(3, 0);
    for (const float v : p.cloud.scalars[0].values) ++got[static_cast<std::size_t>(v)];
    for (std::size_t k = 0; k < 3; ++k) {  // every true point, and at most the sensor's outliers beside them
      EXPECT_GE(got[k], truth[k]) << "sensor " << k;
      EXPECT_LE(got[k], truth[k] + truth[k] / 100) << "sensor " << k;
    }
    for (const auto& d : p.diagnostics)  // synth scans the part's box and 30 mm: the part is at the scan's side
      EXPECT_EQ(d.code, sp::DiagnosticCode::part_at_scan_side) << d.message;
    EXPECT_EQ(m.stale(), 0u);
  }
}

TEST(Line, ASensorThatStopsSendingIsPlannedAroundWithADiagnostic) {
  const sp::SynthScan s = rigBox();
  const auto frames = framesOf(s);
  const std::size_t n = frames[0].size();
  // The left sensor sends nothing for 40 frames in the middle of the part; the merge waits for it
  // 10 frames (what the runner's stall timeout does), then goes on without it; it comes back.
  const std::size_t from = n / 2 - 20, to = n / 2 + 20;
  sp::FrameMerger m(3);
  sp::LineSeparator sep(rigOptions());
  std::vector<sp::LinePart> parts;
  std::size_t resumed = 0;
  for (std::size_t c = 0; c < n; ++c) {
    m.add(0, frames[0][c]), m.add(2, frames[2][c]);
    if (c < from || c >= to) resumed += m.add(1, frames[1][c]) ? 1 : 0;
    if (m.starving(1) && m.held() >= 10) m.lose(1);
    for (const auto& f : m.ready())
      for (auto& p : sep.push(f)) parts.push_back(std::move(p));
  }
  for (const auto& f : m.finish())
    for (auto& p : sep.push(f)) parts.push_back(std::move(p));
  for (auto& p : sep.finish()) parts.push_back(std::move(p));
  EXPECT_EQ(resumed, 1u);
  EXPECT_EQ(m.stale(), 0u);
  ASSERT_EQ(parts.size(), 1u);  // one part, not two
  std::vector<sp::Diagnostic> d;
  for (const auto& x : parts[0].diagnostics)
    if (x.code != sp::DiagnosticCode::part_at_scan_side) d.push_back(x);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].code, sp::DiagnosticCode::sensor_lost);
  EXPECT_EQ(d[0].figures.at("sensor"), 2);  // 1-based: the left one
  EXPECT_EQ(d[0].figures.at("frames_missing"), static_cast<double>(to - from));
  EXPECT_NE(d[0].message.find("'left'"), std::string::npos);
}

TEST(Line, AMergerHandsOutNothingBeforeEverySensorHasSentAndDropsWhatComesTooLate) {
  sp::FrameMerger m(2);
  auto f = [](std::int64_t c) { return sp::ProfileFrame{c, std::nullopt, {{0.0, 100.0}}}; };
  m.add(0, f(1)), m.add(0, f(2));
  EXPECT_TRUE(m.ready().empty());  // sensor 1 has not sent
  EXPECT_TRUE(m.starving(1));
  m.add(1, f(1));
  auto r = m.ready();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].counter, 1);
  EXPECT_TRUE(r[0].samples[0] && r[0].samples[1]);
  m.lose(1);
  r = m.ready();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].counter, 2);
  EXPECT_FALSE(r[0].samples[1]);
  EXPECT_TRUE(m.add(1, f(2)));  // back, but frame 2 was handed out without it
  EXPECT_EQ(m.stale(), 1u);
  EXPECT_FALSE(m.lost(1));
  m.add(0, f(3)), m.add(1, f(3));
  r = m.ready();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_TRUE(r[0].samples[1]);
  m.end(1);
  m.add(0, f(4));
  EXPECT_EQ(m.ready().size(), 1u);  // an ended sensor is not waited for
  sp::LineSeparator sep(rigOptions());
  EXPECT_THROW((void)sep.push(sp::RigFrame{5, std::nullopt, {}}), sp::Error);
}
