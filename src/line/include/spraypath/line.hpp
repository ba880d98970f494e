#pragma once
/// \file line.hpp
/// Line mode, the streaming stage (paper I and V: mixed production on a conveyor): profiles arrive
/// one frame at a time, are assembled into base-frame points (eq. 1–2, y from the frame counter or
/// the encoder, never from the number of frames received), the belt is dropped, and part points are
/// grouped into parts — separated by gaps along the belt and side by side across it — that are
/// handed out as soon as the belt has moved past them.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spraypath/boundary.hpp"
#include "spraypath/diagnostic.hpp"
#include "spraypath/kdtree.hpp"
#include "spraypath/point_cloud.hpp"
#include "spraypath/scan.hpp"
#include "spraypath/scan_neighbours.hpp"

namespace spraypath {

/// One profile as it arrives from the sensor.
struct ProfileFrame {
  std::int64_t counter = 0;              ///< the sensor's frame counter
  std::optional<double> encoder_mm;      ///< belt position from an encoder, mm, when the line has one
  std::vector<Eigen::Vector2d> samples;  ///< (x across the laser line, z range down), sensor frame, mm; NaN z: no return
};

/// The binary frame: "SPF1", int64 counter, float64 encoder position (NaN: none), uint32 sample
/// count n (<= 1,000,000), then n × (float32 x, float32 z); all little endian. 24 + 8n bytes.
[[nodiscard]] std::string encodeFrame(const ProfileFrame& frame);

/// Incremental decoder of a frame stream in profile CSV (`frame,x,z` rows; a frame ends where the
/// counter changes) or in binary frames; feed it bytes as they arrive, in chunks of any size.
/// Garbled CSV lines and damaged binary frames are skipped and counted; binary decoding resyncs
/// on the next "SPF1". Not thread-safe.
class FrameDecoder {
 public:
  enum class Format { csv, binary };
  explicit FrameDecoder(Format format) : format_(format) {}
  /// The frames completed by `bytes`.
  std::vector<ProfileFrame> feed(std::string_view bytes);
  /// End of stream: the frame still open (CSV), and any trailing partial data counted as garbled.
  std::vector<ProfileFrame> finish();
  [[nodiscard]] std::size_t garbled() const noexcept { return garbled_; }  ///< lines or frames skipped

 private:
  Format format_;
  std::string buffer_;
  std::optional<ProfileFrame> current_;  // CSV: the frame being read
  bool first_line_ = true;
  bool resyncing_ = false;
  std::size_t garbled_ = 0;
};

/// Options of part separation.
struct LineOptions {
  ScanOptions scan;              ///< sensor geometry and belt travel per frame (scan.hpp)
  double belt_height_mm = 0;     ///< the belt's height in the base frame, mm
  double belt_tolerance_mm = 3;  ///< points up to this above the belt are belt, mm, > 0
  double gap_mm = 10;  ///< a part is complete once this much belt has been seen without its points, mm, > 0 (frames lost in a
                       ///< counter jump are not seen: they count as one frame)
  /// A part also ends once this much belt has been seen right across it: frames without its
  /// points whose belt returns cover its whole width (no gap wider than 4 sample pitches, at
  /// least 1 mm); a frame with no returns there (a shadow) is no evidence. Ends a part sooner than
  /// gap_mm where the sensor shows the belt; pieces this far apart along the belt are then
  /// separate parts. One frame of the belt right across is the evidence (a part has no material
  /// in that slice), so the default is one frame at 1 mm pitch. mm, >= 0 (0: off, gap_mm alone;
  /// line config separation.end_on_belt_mm).
  double end_on_belt_mm = 1;
  double side_gap_mm = 20;       ///< part points closer than this across the belt belong to one part, mm, > 0
  double max_length_mm = 3000;   ///< a part longer than this along the belt is cut here, with a warning, mm, > 0
  std::size_t min_points = 200;  ///< parts with fewer points are debris: dropped and counted, >= 1
  double edge_margin_mm = 3;     ///< a part this close to the scan's side edge is flagged, mm, >= 0
  /// Index each part in blocks of this many points while it is scanned (LinePart::index_blocks),
  /// so that its k-d tree is nearly built when it completes (0: off; line config
  /// separation.index_block_points).
  std::size_t index_block_points = 32768;
  /// Find each part's neighbourhoods while it is scanned (LinePart::neighbours: plan()'s spacing,
  /// isolated points and pieces, profile by profile); the line runner sets radius_spacings and
  /// min_neighbors to its plan's outlier options. nullopt: off (line config
  /// separation.neighbours_while_scanning false).
  std::optional<ScanNeighbourOptions> neighbours = ScanNeighbourOptions{};
  /// Also the boundary verdicts while it is scanned (LinePart::boundary), with these options: the
  /// plan's edge boundary options (the line runner sets them from its plan). Needs neighbours (for
  /// the spacing estimate) and index_block_points. nullopt: off (line config
  /// separation.boundary_while_scanning false).
  std::optional<BoundaryOptions> boundary = BoundaryOptions{};
  /// Several line sensors on the one encoder (line config scan.sensors): each sensor's extrinsic
  /// and range limits replace `scan`'s (its pitch, speed and rate still give the belt travel);
  /// frames come as RigFrame, a part's points carry their sensor in a "sensor" scalar field, and
  /// the work while scanning (neighbours, boundary) is off: it reads one sensor's profile as one
  /// row of an organised grid. nullopt: the one sensor of `scan`.
  std::optional<ScanRig> rig;
  void validate() const;  ///< throws Error(usage)
};

/// One frame of every sensor of a rig at one encoder position (what FrameMerger hands out).
struct RigFrame {
  std::int64_t counter = 0;
  std::optional<double> encoder_mm;  ///< the first sensor's that has one
  /// Per sensor, in the rig's order: its samples, or nullopt where it sent no frame with this counter.
  std::vector<std::optional<std::vector<Eigen::Vector2d>>> samples;
};

/// Merges the frame streams of a rig's sensors by frame counter (one encoder: frame c of every
/// sensor is the same belt position). A frame is handed out once every sensor still waited for
/// has sent it or a later one; a sensor whose stream ended, or that the caller gave up on (lose():
/// it stopped sending while the others went on), is not waited for, and its frames that come
/// after the merge has passed them are stale (counted, dropped). Deterministic: the same frames
/// in the same per-sensor order give the same merged frames, whatever the interleaving. Not
/// thread-safe.
class FrameMerger {
 public:
  explicit FrameMerger(std::size_t sensors);
  /// A frame of `sensor`, in that sensor's order. Returns true where the sensor had been lost
  /// (it is waited for again from here on).
  bool add(std::size_t sensor, ProfileFrame frame);
  void end(std::size_t sensor);   ///< its stream ended: not waited for any more
  void lose(std::size_t sensor);  ///< given up on: not waited for until it sends again
  /// The frames every waited-for sensor has passed, in counter order.
  [[nodiscard]] std::vector<RigFrame> ready();
  /// Every frame held, in counter order (the end of the streams).
  [[nodiscard]] std::vector<RigFrame> finish();
  /// Waited for, with nothing held: the merge is waiting on it.
  [[nodiscard]] bool starving(std::size_t sensor) const;
  [[nodiscard]] bool lost(std::size_t sensor) const { return state_[sensor] == State::lost; }
  [[nodiscard]] bool ended(std::size_t sensor) const { return state_[sensor] == State::ended; }
  [[nodiscard]] std::size_t held(std::size_t sensor) const { return held_[sensor]; }  ///< its frames not handed out
  [[nodiscard]] std::size_t held() const noexcept { return frames_.size(); }          ///< merged frames not handed out
  [[nodiscard]] std::uint64_t stale() const noexcept { return stale_; }  ///< frames that came after the merge passed them

 private:
  enum class State { waiting, lost, ended };
  std::vector<RigFrame> take(std::int64_t up_to);
  std::vector<State> state_;
  std::vector<std::optional<std::int64_t>> last_;  // per sensor: its latest counter
  std::vector<std::size_t> held_;
  std::vector<std::pair<std::int64_t, RigFrame>> frames_;  // sorted by counter
  std::optional<std::int64_t> passed_;                     // the latest counter handed out
  std::uint64_t stale_ = 0;
};

/// One part found on the belt.
struct LinePart {
  std::uint64_t sequence = 0;    ///< 1, 2, … in completion order
  std::uint64_t track = 0;       ///< the id its LineEvent::started carried
  PointCloud cloud;              ///< its points, base frame, mm
  std::int64_t first_frame = 0;  ///< frame counter of its first and last points
  std::int64_t last_frame = 0;
  double first_belt_mm = 0;  ///< belt position of its first frame (encoder, else counter × pitch), mm: its trigger (conveyor.hpp)
  Eigen::Vector2d min{0, 0}, max{0, 0};  ///< x, y extent, mm
  bool touches_side = false;             ///< within edge_margin of the scan's side edge: may be cut off
  bool split = false;                    ///< cut at max_length: the rest follows as the next part
  bool continued = false;                ///< the rest of a part cut at max_length
  Diagnostics diagnostics;               ///< for the event log: part_at_scan_side, part_cut_at_max_length, part_continued
  /// The runs of frames never sent while it passed (each with a frames_missing_in_part diagnostic),
  /// for its plan (PlanOptions::scan_gaps): one part with a hole in its scan there.
  std::vector<ScanGap> scan_gaps;
  std::vector<KdBlock>
      index_blocks;  ///< with LineOptions::index_block_points: indexes of ranges of `cloud` (KdTree(cloud.points, blocks))
  /// With LineOptions::neighbours: the work done on `cloud` while it was scanned; finish() it, then
  /// hand it to plan() (PlanCache::neighbours). Where two tracks joined, done again on their rows
  /// merged in belt order.
  std::optional<ScanNeighbours> neighbours;
  /// With LineOptions::boundary: boundary verdicts found while it was scanned; finish() it, then
  /// hand it to plan() (PlanCache::boundary). Found again where two tracks joined, as `neighbours`.
  std::optional<ScanBoundary> boundary;
};

/// What happened to the groups on the belt during one push() or finish(), for the event log. A
/// group is a track from its first points on: it ends completed (a LinePart with its track id),
/// joined into another track, or dropped as debris. Only a track that holds min_points (a part,
/// once it is complete) is `started`, in the frame it gets there; a `joined` track was started
/// (one that joins before it holds min_points is just its points, in the track it joins), and
/// a `debris` track never was. Every started track ends completed or joined.
struct LineEvent {
  enum class Kind { started, joined, debris };
  Kind kind = Kind::started;
  std::uint64_t track = 0;          ///< 1, 2, … in the order tracks start (debris tracks too)
  std::uint64_t into = 0;           ///< joined: the track it became part of
  std::int64_t frame = 0;           ///< the frame counter it happened at
  double y_mm = 0;                  ///< belt position of that frame, mm
  double x_lo_mm = 0, x_hi_mm = 0;  ///< started: its across-belt extent so far, mm
  std::size_t points = 0;           ///< started, debris: its points
};

/// Counters of a stream.
struct LineStats {
  std::uint64_t frames = 0;          ///< frames pushed
  std::uint64_t dropped_frames = 0;  ///< frames missing from the counter sequence
  std::uint64_t frame_jumps = 0;     ///< places where the counter jumped
  std::uint64_t stale_frames = 0;    ///< frames whose counter went backwards (ignored)
  std::uint64_t samples = 0;         ///< samples seen
  std::uint64_t no_return = 0;       ///< samples without a valid range
  std::uint64_t belt_points = 0;     ///< points dropped as belt
  std::uint64_t parts = 0;           ///< parts handed out
  std::uint64_t debris = 0;          ///< groups dropped as smaller than min_points
  std::uint64_t splits = 0;          ///< parts cut at max_length
};

/// Streaming part separation. Feed frames in arrival order with push(); each call returns the
/// parts that became complete. Not thread-safe (one stream, one separator); deterministic: the same
/// frames give the same parts. Memory holds only the parts still on the belt.
class LineSeparator {
 public:
  explicit LineSeparator(const LineOptions& options);

  /// One frame: its counter, its samples (x across the laser line, z the range down, sensor frame,
  /// mm; NaN or <= 0: no return) and, when the line has one, the encoder position (mm of belt
  /// travel, replacing counter × pitch). O(samples + open parts).
  std::vector<LinePart> push(std::int64_t counter, const std::vector<Eigen::Vector2d>& samples,
                             std::optional<double> encoder_mm = std::nullopt);

  /// One frame of every sensor of LineOptions::rig (a sensor without a frame there: its part of
  /// the belt unseen; each part counts such frames for its `sensor_lost` diagnostic).
  std::vector<LinePart> push(const RigFrame& frame);

  /// The end of the stream: every part still open is complete.
  std::vector<LinePart> finish();

  [[nodiscard]] const LineStats& stats() const noexcept { return stats_; }
  [[nodiscard]] std::size_t openParts() const noexcept { return open_.size(); }
  /// What the last push() or finish() did to the tracks (replaced by every call).
  [[nodiscard]] const std::vector<LineEvent>& events() const noexcept { return events_; }
  /// The tracks still open: (track, points), oldest first — what a stop leaves unfinished.
  [[nodiscard]] std::vector<std::pair<std::uint64_t, std::size_t>> openTracks() const;

 private:
  struct Open {
    PointCloud cloud;
    std::vector<std::int64_t> frames;  // per point
    double x_lo = 0, x_hi = 0;         // across-belt extent of its latest frame
    double y_first = 0, y_last = 0;
    double x_min = 0, x_max = 0;
    bool continued = false;
    std::uint64_t track = 0;
    double quiet_mm = 0;          // belt seen since its last points
    double clear_mm = 0;          // of which with belt returns right across it
    std::vector<KdBlock> blocks;  // index_block_points: blocks over [0, indexed)
    std::size_t indexed = 0;
    std::optional<ScanNeighbours> neighbours;
    std::optional<ScanBoundary> boundary;
    std::vector<float> sensor;  // a rig: per point, its sensor
    bool started = false;       // holds min_points: its started event is out
    struct Row {
      std::int64_t frame = 0;
      double y = 0;                    // belt position, mm
      std::size_t begin = 0, end = 0;  // its points in `cloud`
    };
    std::vector<Row> rows;  // one per frame with points, in belt order
  };
  // One frame being separated: where it lies, its part points (sorted across the belt) in runs,
  // where it saw the belt, and which open part each run belongs to (a union-find over open_).
  struct Frame {
    std::int64_t counter = 0;
    double y = 0, step = 0;  // belt position, mm; belt seen since the last frame, mm
    std::vector<Eigen::Vector3f> points;
    std::vector<float> sensor;                              // a rig: per point, its sensor
    std::vector<std::pair<std::size_t, std::size_t>> runs;  // [begin, end) of points
    std::vector<double> belt_x;                             // where it sees the belt, across it
    std::size_t valid = 0;                                  // samples with a return
    std::vector<std::size_t> owner, run_part;
    std::vector<bool> touched;  // per open part: points in this frame
    [[nodiscard]] std::size_t root(std::size_t k) const {
      while (owner[k] != k) k = owner[k];
      return k;
    }
  };
  LinePart close(Open& part, bool split);
  void rigSensors(Open& part, LinePart& done) const;  // after done's frames are set
  void startScanWork(Open& part) const;               // the work done while a new track is scanned (neighbours, boundary)
  [[nodiscard]] bool place(Frame& f, std::optional<double> encoder_mm);  // false: a stale frame
  void addSamples(Frame& f, const std::vector<Eigen::Vector2d>& samples, std::size_t sensor);
  void makeRuns(Frame& f);
  std::vector<LinePart> separate(Frame& f);
  void matchRuns(Frame& f);
  void joinParts(const Frame& f, std::size_t before);
  void merge(Open& into, Open& from) const;
  [[nodiscard]] bool appendLate(Open& into, Open& from) const;
  static void appendPoints(Open& to, const Open& from, std::size_t b, std::size_t e);
  void addPoints(Frame& f);
  void scanRow(Open& part, std::size_t begin, std::int64_t frame, double y) const;
  std::vector<LinePart> closeParts(const Frame& f);

  struct Sensor {
    Eigen::Matrix4d to_base;
    double min_range = 0, max_range = 0;  // max: infinity without a limit
  };
  LineOptions o_;
  std::vector<Sensor> sensors_;  // the rig's, or the one of `scan`
  // A rig: per sensor, the counters of the frames it sent nothing for, while parts are open.
  std::vector<std::vector<std::int64_t>> absent_;
  // The frames never sent (counter jumps: the first and last counter missing, the belt positions of
  // the frames either side), while parts are open.
  struct Gap {
    std::int64_t from = 0, to = 0;
    double from_mm = 0, to_mm = 0;
  };
  std::vector<Gap> gaps_;
  void sayGaps(LinePart& d) const;
  void forgetTheBelt();
  LineStats stats_;
  std::vector<Open> open_;
  std::optional<std::int64_t> last_counter_;
  double last_y_ = 0;
  double fov_lo_ = 0, fov_hi_ = 0;
  bool fov_seen_ = false;
  std::uint64_t sequence_ = 0;
  std::uint64_t tracks_ = 0;
  std::vector<LineEvent> events_;
};

}  // namespace spraypath
