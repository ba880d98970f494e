// Point-cloud I/O: real files from ../shared/data against the values in its MANIFEST.md, round
// trips of every format and encoding, hand-written files of each header variant, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>

#include "spraypath/io.hpp"

namespace sp = spraypath;
namespace fs = std::filesystem;

namespace {

struct ManifestRow {
  const char* file;
  sp::FileFormat format;
  sp::Encoding encoding;
  std::size_t points, faces;
  Eigen::Vector3f min, max, first, last;
  bool normals;
};

// Values copied from ../shared/data/MANIFEST.md (metres, rounded to 4 decimals).
const ManifestRow kManifest[] = {
    {"lms400_table_scene_downsampled.pcd",
     sp::FileFormat::pcd,
     sp::Encoding::ascii,
     41049,
     0,
     {-1.1235f, -0.6910f, -1.9210f},
     {0.9281f, 0.5333f, -1.0252f},
     {-0.1253f, -0.2815f, -1.9203f},
     {-0.6943f, 0.0314f, -1.0282f},
     false},
    {"rosi_kinect_table_with_boxes.pcd",
     sp::FileFormat::pcd,
     sp::Encoding::binary_compressed,
     23239,
     0,
     {-0.8253f, -0.4931f, -0.0045f},
     {0.7756f, 0.6749f, 0.3211f},
     {0.4557f, -0.4812f, 0.1685f},
     {-0.8042f, 0.6749f, -0.0045f},
     false},
    {"pcl_table_scene_mug_stereo_organized.pcd",
     sp::FileFormat::pcd,
     sp::Encoding::binary_compressed,
     209280,
     0,
     {-0.4564f, -0.5107f, 0.6900f},
     {0.7152f, 0.1792f, 2.5927f},
     {-0.3819f, -0.4482f, 2.0258f},
     {0.2254f, 0.1790f, 0.7029f},
     false},
    {"noether_raw_mesh_curved_scan.ply",
     sp::FileFormat::ply,
     sp::Encoding::binary_little_endian,
     29768,
     56884,
     {-0.8408f, 0.7027f, 0.5518f},
     {0.4362f, 1.2651f, 0.7574f},
     {-0.8320f, 0.8723f, 0.5705f},
     {-0.8406f, 0.8917f, 0.6152f},
     false},
    {"roscon_ring_with_holes_scan.ply",
     sp::FileFormat::ply,
     sp::Encoding::binary_little_endian,
     19190,
     35630,
     {-0.8995f, -0.6087f, 0.0756f},
     {0.9065f, 0.5458f, 0.1766f},
     {0.3569f, -0.1085f, 0.1295f},
     {-0.6752f, 0.4165f, 0.0875f},
     true},
};

void expectNear(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float tol, const std::string& what) {
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol) << what << ": " << a.transpose() << " vs " << b.transpose();
}

sp::PointCloud randomCloud(std::size_t n, bool normals, bool labels, bool scalar, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-500.f, 500.f);
  sp::PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.points.emplace_back(u(rng), u(rng), u(rng) / 10);
    if (normals) c.normals.push_back(Eigen::Vector3f(u(rng), u(rng), u(rng)).normalized());
    if (labels) c.labels.push_back(static_cast<std::uint8_t>(i % 3));
  }
  if (scalar) {
    sp::ScalarField f{"thickness", {}};
    for (std::size_t i = 0; i < n; ++i) f.values.push_back(u(rng));
    c.scalars.push_back(f);
  }
  return c;
}

sp::ErrorKind kindOf(const std::string& bytes, const std::string& name, std::string* message = nullptr) {
  try {
    (void)sp::readBuffer(bytes, name);
  } catch (const sp::Error& e) {
    if (message) *message = e.what();
    return e.kind();
  }
  return static_cast<sp::ErrorKind>(0);
}

// Bytes of v in little- and big-endian order (the test machines are little endian).
template <typename T>
std::string le(T v) {
  std::string s(sizeof(T), '\0');
  std::memcpy(s.data(), &v, sizeof(T));
  return s;
}
template <typename T>
std::string be(T v) {
  std::string s = le(v);
  std::reverse(s.begin(), s.end());
  return s;
}

}  // namespace

TEST(SharedData, EveryFileMatchesTheManifest) {
  for (const auto& row : kManifest) {
    SCOPED_TRACE(row.file);
    const auto r = sp::readFile(fs::path(SPRAYPATH_SHARED_DATA) / row.file);
    EXPECT_EQ(r.format, row.format);
    EXPECT_EQ(r.encoding, row.encoding);
    ASSERT_EQ(r.cloud.size(), row.points);
    EXPECT_EQ(r.faces.size(), row.faces);
    EXPECT_EQ(r.cloud.hasNormals(), row.normals);
    const sp::Aabb box = sp::boundingBox(r.cloud.points);
    const float tol = 0.51e-4f + 1e-6f;
    expectNear(box.min, row.min, tol, "bbox min");
    expectNear(box.max, row.max, tol, "bbox max");
    expectNear(r.cloud.points.front(), row.first, tol, "first point");
    expectNear(r.cloud.points.back(), row.last, tol, "last point");
    for (const auto& p : r.cloud.points) ASSERT_TRUE(p.allFinite());
  }
}

TEST(SharedData, OrganisedCloudDropsNaNPoints) {
  const auto r = sp::readFile(fs::path(SPRAYPATH_SHARED_DATA) / "pcl_table_scene_mug_stereo_organized.pcd");
  EXPECT_EQ(r.width, 640u);
  EXPECT_EQ(r.height, 480u);
  EXPECT_EQ(r.declared_points, 307200u);
  EXPECT_EQ(r.dropped_non_finite, 307200u - 209280u);
}

TEST(Pcd, ViewpointIsTheSensorOriginScaledAndWrittenBack) {
  const std::string text =
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
      "VIEWPOINT 0.5 -1 2 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n";
  const auto r = sp::readBuffer(text, "vp.pcd", {sp::Units::m});
  ASSERT_TRUE(r.cloud.sensor_origin);
  EXPECT_LE((*r.cloud.sensor_origin - Eigen::Vector3d(500, -1000, 2000)).norm(), 1e-9);
  const auto back = sp::readBuffer(sp::encodeCloud(r.cloud, sp::FileFormat::pcd, sp::Encoding::ascii), "back.pcd");
  ASSERT_TRUE(back.cloud.sensor_origin);
  EXPECT_LE((*back.cloud.sensor_origin - Eigen::Vector3d(500, -1000, 2000)).norm(), 1e-6);
  EXPECT_THROW((void)sp::readBuffer("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
                                    "VIEWPOINT 0 zero 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2 3\n",
                                    "bad.pcd"),
               sp::Error);
  // The real stereo capture: its camera at the origin.
  const auto mug = sp::readFile(fs::path(SPRAYPATH_SHARED_DATA) / "pcl_table_scene_mug_stereo_organized.pcd");
  ASSERT_TRUE(mug.cloud.sensor_origin);
  EXPECT_EQ(mug.cloud.sensor_origin->norm(), 0.0);
}

TEST(SharedData, MetresAreConvertedToMillimetres) {
  const auto r = sp::readFile(fs::path(SPRAYPATH_SHARED_DATA) / "roscon_ring_with_holes_scan.ply", {sp::Units::m});
  expectNear(r.cloud.points.front(), Eigen::Vector3f(356.9f, -108.5f, 129.5f), 0.051f, "first point in mm");
  EXPECT_EQ(r.units, sp::Units::m);
  // Normals are directions: never scaled.
  EXPECT_NEAR(r.cloud.normals.front().norm(), 1.0f, 1e-3f);
}

TEST(SharedData, MeshFacesIndexValidVertices) {
  const auto r = sp::readFile(fs::path(SPRAYPATH_SHARED_DATA) / "noether_raw_mesh_curved_scan.ply");
  for (const auto& f : r.faces)
    for (auto v : f) ASSERT_LT(v, r.cloud.size());
}

struct RoundTripCase {
  sp::FileFormat format;
  sp::Encoding encoding;
  bool normals, labels, scalars, faces;
};

class RoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(RoundTrip, WritesAndReadsBackExactly) {
  const auto c = GetParam();
  const sp::PointCloud cloud = randomCloud(500, c.normals, c.labels, c.scalars);
  std::vector<std::array<std::uint32_t, 3>> faces;
  if (c.faces)
    for (std::uint32_t i = 0; i + 2 < 500; i += 3) faces.push_back({i, i + 1, i + 2});
  const std::string bytes = sp::encodeCloud(cloud, c.format, c.encoding, faces);
  // Detection must not rely on the extension.
  const auto r = sp::readBuffer(bytes, "no_extension");
  EXPECT_EQ(r.format, c.format);
  EXPECT_EQ(r.encoding, c.encoding);
  ASSERT_EQ(r.cloud.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_EQ(r.cloud.points[i], cloud.points[i]) << i;
    if (c.normals) {
      ASSERT_EQ(r.cloud.normals[i], cloud.normals[i]) << i;
    }
    if (c.labels) {
      ASSERT_EQ(r.cloud.labels[i], cloud.labels[i]) << i;
    }
  }
  if (c.faces) {
    EXPECT_EQ(r.faces, faces);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Formats, RoundTrip,
    ::testing::Values(RoundTripCase{sp::FileFormat::ply, sp::Encoding::ascii, true, true, true, true},
                      RoundTripCase{sp::FileFormat::ply, sp::Encoding::binary_little_endian, true, true, true, true},
                      RoundTripCase{sp::FileFormat::ply, sp::Encoding::binary_big_endian, true, true, true, true},
                      RoundTripCase{sp::FileFormat::pcd, sp::Encoding::ascii, true, true, true, false},
                      RoundTripCase{sp::FileFormat::pcd, sp::Encoding::binary, true, true, true, false},
                      RoundTripCase{sp::FileFormat::pcd, sp::Encoding::binary_compressed, true, true, true, false},
                      RoundTripCase{sp::FileFormat::xyz, sp::Encoding::ascii, true, true, true, false},
                      RoundTripCase{sp::FileFormat::xyz, sp::Encoding::ascii, false, false, false, false}),
    [](const ::testing::TestParamInfo<RoundTripCase>& info) {
      return std::string(sp::toString(info.param.format)) + "_" + std::string(sp::toString(info.param.encoding)) +
             (info.param.normals ? "_attributes" : "_plain");
    });

TEST(Stl, BinaryAndAsciiRoundTripWithSharedVertices) {
  // Two triangles sharing an edge: 4 unique vertices after reading.
  sp::PointCloud c;
  c.points = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 1.5f}};
  const std::vector<std::array<std::uint32_t, 3>> faces{{0, 1, 2}, {0, 2, 3}};
  for (auto enc : {sp::Encoding::binary, sp::Encoding::ascii}) {
    const auto r = sp::readBuffer(sp::encodeCloud(c, sp::FileFormat::stl, enc, faces), "x.bin");
    EXPECT_EQ(r.format, sp::FileFormat::stl);
    EXPECT_EQ(r.encoding, enc);
    ASSERT_EQ(r.cloud.size(), 4u);
    ASSERT_EQ(r.faces.size(), 2u);
    for (std::size_t f = 0; f < 2; ++f)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(r.cloud.points[r.faces[f][k]], c.points[faces[f][k]]);
  }
}

TEST(Obj, ReadsPolygonsSlashesAndNegativeIndices) {
  const std::string text =
      "# quad and a triangle\nmtllib x.mtl\no part\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1\nf -4 -3 -1\n";
  const auto r = sp::readBuffer(text, "part.txt");
  EXPECT_EQ(r.format, sp::FileFormat::obj);
  ASSERT_EQ(r.cloud.size(), 4u);
  ASSERT_EQ(r.faces.size(), 3u);
  EXPECT_EQ(r.faces[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(r.faces[1], (std::array<std::uint32_t, 3>{0, 2, 3}));
  EXPECT_EQ(r.faces[2], (std::array<std::uint32_t, 3>{0, 1, 3}));
}

TEST(Ply, BigEndianDoublesIntegersAndSkippedElements) {
  // An element before the vertices, double x, float y, int z, an extra property and a face list
  // with uint indices: everything but x, y, z and faces must be skipped correctly.
  std::string h =
      "ply\nformat binary_big_endian 1.0\ncomment test\nelement camera 1\nproperty float fov\n"
      "property list uchar int ids\nelement vertex 2\nproperty double x\nproperty float y\nproperty int z\n"
      "property uchar red\nelement face 1\nproperty list uchar uint vertex_indices\nproperty short flag\nend_header\n";
  std::string body = be(1.5f) + std::string(1, '\2') + std::string("\0\0\0\1\0\0\0\2", 8);
  body += be(1.25) + be(-2.5f) + be<std::int32_t>(-7) + std::string(1, '\xff');
  body += be(3e3) + be(4.0f) + be<std::int32_t>(12) + std::string(1, '\1');
  body += std::string(1, '\3') + be<std::int32_t>(0) + be<std::int32_t>(1) + be<std::int32_t>(2) + std::string("\0\5", 2);
  // A three-vertex face on a two-vertex cloud must be reported, not read out of bounds.
  std::string msg;
  EXPECT_EQ(kindOf(h + body, "be.ply", &msg), sp::ErrorKind::bad_input);
  EXPECT_NE(msg.find("vertex"), std::string::npos) << msg;
  // With valid indices it reads.
  body.replace(body.size() - 2 - 12, 12, be<std::int32_t>(0) + be<std::int32_t>(1) + be<std::int32_t>(0));
  const auto r = sp::readBuffer(h + body, "be.ply");
  ASSERT_EQ(r.cloud.size(), 2u);
  EXPECT_EQ(r.cloud.points[0], Eigen::Vector3f(1.25f, -2.5f, -7.f));
  EXPECT_EQ(r.cloud.points[1], Eigen::Vector3f(3000.f, 4.f, 12.f));
  EXPECT_EQ(r.faces.size(), 1u);
}

TEST(Ply, AsciiWithCrLfIntegersAndComments) {
  const std::string text =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nelement vertex 3\r\nproperty int x\r\nproperty int y\r\n"
      "property int z\r\nproperty float nx\r\nproperty float ny\r\nproperty float nz\r\nend_header\r\n"
      "1 2 3 0 0 1\r\n4 5 6 0 1 0\r\n-7 8 9 1 0 0\r\n";
  const auto r = sp::readBuffer(text, "a.ply");
  ASSERT_EQ(r.cloud.size(), 3u);
  EXPECT_EQ(r.cloud.points[2], Eigen::Vector3f(-7, 8, 9));
  EXPECT_EQ(r.cloud.normals[1], Eigen::Vector3f(0, 1, 0));
}

TEST(Pcd, FieldsInAnyOrderExtraFieldsAndCounts) {
  // z first, a 3-wide extra field, x as double, y as float, an unsigned label.
  const std::string head =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS z hist x y label\nSIZE 4 2 8 4 4\nTYPE F U F F U\nCOUNT 1 3 1 1 1\n"
      "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n";
  const std::string ascii = head + "DATA ascii\n3 1 2 3 1.5 2 1\nnan 0 0 0 4 5 2\n";
  auto r = sp::readBuffer(ascii, "a.pcd");
  ASSERT_EQ(r.cloud.size(), 1u);  // the NaN point is dropped
  EXPECT_EQ(r.dropped_non_finite, 1u);
  EXPECT_EQ(r.cloud.points[0], Eigen::Vector3f(1.5f, 2.f, 3.f));
  EXPECT_EQ(r.cloud.labels[0], 1);
  std::string bin = head + "DATA binary\n";
  bin +=
      le(3.0f) + le<std::uint16_t>(1) + le<std::uint16_t>(2) + le<std::uint16_t>(3) + le(1.5) + le(2.0f) + le<std::uint32_t>(1);
  bin +=
      le(6.0f) + le<std::uint16_t>(0) + le<std::uint16_t>(0) + le<std::uint16_t>(0) + le(4.0) + le(5.0f) + le<std::uint32_t>(2);
  r = sp::readBuffer(bin, "b.pcd");
  ASSERT_EQ(r.cloud.size(), 2u);
  EXPECT_EQ(r.cloud.points[1], Eigen::Vector3f(4.f, 5.f, 6.f));
  EXPECT_EQ(r.cloud.labels[1], 2);
}

TEST(Xyz, SeparatorsHeadersAndExtraColumns) {
  auto r = sp::readBuffer("1,2,3,255,0,0\n4,5,6,0,255,0\n", "a.csv");
  ASSERT_EQ(r.cloud.size(), 2u);
  EXPECT_EQ(r.cloud.points[1], Eigen::Vector3f(4, 5, 6));
  r = sp::readBuffer("# comment\nintensity\tX\tY\tZ\n9\t1\t2\t3\n", "a.txt");
  ASSERT_EQ(r.cloud.size(), 1u);
  EXPECT_EQ(r.cloud.points[0], Eigen::Vector3f(1, 2, 3));
  r = sp::readBuffer("x y z nx ny nz\n1 2 3 0 0 1\n", "a.xyz");
  ASSERT_TRUE(r.cloud.hasNormals());
  EXPECT_EQ(r.cloud.normals[0], Eigen::Vector3f(0, 0, 1));
  r = sp::readBuffer("1 2 3\n4 nan 6\n7 8 9\n", "a.xyz");
  EXPECT_EQ(r.cloud.size(), 2u);
  EXPECT_EQ(r.dropped_non_finite, 1u);
}

TEST(Detect, ContentWinsOverExtension) {
  const sp::PointCloud c = randomCloud(10, false, false, false);
  EXPECT_EQ(sp::readBuffer(sp::encodeCloud(c, sp::FileFormat::ply, sp::Encoding::ascii), "cloud.xyz").format,
            sp::FileFormat::ply);
  EXPECT_EQ(sp::readBuffer(sp::encodeCloud(c, sp::FileFormat::pcd, sp::Encoding::binary), "cloud.ply").format,
            sp::FileFormat::pcd);
}

TEST(BadInput, EachProblemIsReportedWithTheFileName) {
  const sp::PointCloud c = randomCloud(100, true, false, false);
  const std::string ply = sp::encodeCloud(c, sp::FileFormat::ply, sp::Encoding::binary_little_endian);
  const std::string pcd = sp::encodeCloud(c, sp::FileFormat::pcd, sp::Encoding::binary);
  const std::string pcdz = sp::encodeCloud(c, sp::FileFormat::pcd, sp::Encoding::binary_compressed);
  const std::string ply_ascii = sp::encodeCloud(c, sp::FileFormat::ply, sp::Encoding::ascii);
  struct Case {
    const char* what;
    std::string bytes;
    const char* expect;  // part of the message
  };
  std::string corrupt = pcdz;
  for (std::size_t i = corrupt.size() - 40; i < corrupt.size(); ++i) corrupt[i] = '\xff';
  std::string wrong_count = ply;
  wrong_count.replace(wrong_count.find("vertex 100"), 10, "vertex 101");
  std::string more_data = ply_ascii + "1 2 3 0 0 1\n";
  std::string pcd_points = pcd;
  pcd_points.replace(pcd_points.find("POINTS 100"), 10, "POINTS 999");
  const Case cases[] = {
      {"empty file", "", "empty"},
      {"binary garbage", std::string("\x01\x02\x03\x00\x7f", 5), "unrecognised"},
      {"truncated binary ply", ply.substr(0, ply.size() - 7), "truncated"},
      {"ply without end_header", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "end_header"},
      {"ply unknown type", "ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", "unknown property type"},
      {"ply unknown format", "ply\nformat binary_middle_endian 1.0\nend_header\n", "unknown format"},
      {"ply without xyz", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float a\nend_header\n1\n", "x, y and z"},
      {"ply count larger than data", wrong_count, "truncated"},
      {"ply more data than declared", more_data, "more data"},
      {"ply ascii not a number",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n1 two 3\n",
       "expected a number"},
      {"pcd truncated", pcd.substr(0, pcd.size() - 5), "truncated"},
      {"pcd corrupt compressed", corrupt, "compressed"},
      {"pcd points disagree", pcd_points, "disagrees"},
      {"pcd missing DATA", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\n", "DATA"},
      {"pcd size count mismatch", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
       "SIZE"},
      {"pcd ascii short row", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 5\n",
       "expected 3 values"},
      // Found by fuzzing: a header whose last line has no newline must not read past the end.
      {"pcd DATA without newline", "FIELDS x y z\nSIZE 1 4 4\nTYPE I F F\nPOINTS 2\nDATA binary", "truncated"},
      {"ply end_header without newline",
       "ply\nformat binary_big_endian 1.0\nelement vertex 5\nproperty float x\n"
       "property int32 y\nproperty uint8 z\nend_header",
       "truncated"},
      {"ply text after end_header", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header 1 2\n", "end_header"},
      {"xyz garbage row", "1 2 3\n4 5 six\n", "line 2"},
      {"obj bad face", "v 0 0 0\nf 1 2 3\n", "does not exist"},
      {"stl ascii truncated", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n", "endsolid"},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.what);
    std::string msg;
    EXPECT_EQ(kindOf(k.bytes, "bad_file.dat", &msg), sp::ErrorKind::bad_input);
    EXPECT_NE(msg.find("bad_file.dat"), std::string::npos) << msg;
    EXPECT_NE(msg.find(k.expect), std::string::npos) << msg;
  }
}

TEST(BadInput, UnreadableAndMissingFiles) {
  EXPECT_THROW((void)sp::readFile("/nonexistent/cloud.ply"), sp::Error);
  EXPECT_THROW((void)sp::readFile(::testing::TempDir()), sp::Error);
}

TEST(Write, AtomicWriteLeavesNothingBehindOnFailure) {
  const sp::PointCloud c = randomCloud(10, false, false, false);
  const fs::path dir = fs::path(::testing::TempDir()) / "spraypath_atomic";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Unknown extension: usage error, no file.
  EXPECT_THROW(sp::writeCloud(dir / "out.unknown", c), sp::Error);
  // Missing folder: output error.
  try {
    sp::writeCloud(dir / "missing" / "out.ply", c);
    FAIL() << "expected an error";
  } catch (const sp::Error& e) {
    EXPECT_EQ(e.kind(), sp::ErrorKind::output);
  }
  // A directory in the way of the final name: output error, and no temporary file remains.
  fs::create_directories(dir / "taken.ply");
  EXPECT_THROW(sp::writeCloud(dir / "taken.ply", c), sp::Error);
  sp::writeCloud(dir / "ok.ply", c);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);  // only ok.ply
  EXPECT_EQ(sp::readFile(dir / "ok.ply").cloud.size(), 10u);
}

TEST(Write, MeshFormatsAndUnits) {
  sp::Mesh m;
  m.vertices = {{0, 0, 0}, {1000, 0, 0}, {0, 1000, 0}};
  m.faces = {{0, 1, 2}};
  const fs::path dir = fs::path(::testing::TempDir());
  for (const char* name : {"m.ply", "m.stl", "m.obj"}) {
    sp::writeMesh(dir / name, m, {.format = std::nullopt, .encoding = std::nullopt, .units = sp::Units::m});
    const auto r = sp::readFile(dir / name, {sp::Units::m});
    ASSERT_EQ(r.faces.size(), 1u) << name;
    EXPECT_NEAR(r.cloud.points[r.faces[0][1]].x(), 1000.f, 1e-3f) << name;
  }
  EXPECT_THROW(sp::writeMesh(dir / "m.pcd", m), sp::Error);
}

TEST(Ply, ScalarPropertiesRoundTripButColoursAreNotScalars) {
  // A simulated film is written as a float `thickness` property and read back as a scalar field.
  sp::PointCloud c;
  c.points = {{0, 0, 0}, {1, 2, 3}, {-4, 5, 6}};
  c.scalars.push_back({"thickness", {12.5f, 0.f, 33.25f}});
  for (auto enc : {sp::Encoding::ascii, sp::Encoding::binary, sp::Encoding::binary_big_endian}) {
    const auto r = sp::readBuffer(sp::encodeCloud(c, sp::FileFormat::ply, enc), "t.ply");
    ASSERT_EQ(r.cloud.scalars.size(), 1u);
    EXPECT_EQ(r.cloud.scalars[0].name, "thickness");
    EXPECT_EQ(r.cloud.scalars[0].values, c.scalars[0].values);
  }
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty ushort intensity\nend_header\n"
      "0 0 0 255 0 0 100\n1 1 1 0 255 0 200\n";
  const auto r = sp::readBuffer(text, "c.ply");
  ASSERT_EQ(r.cloud.scalars.size(), 1u);
  EXPECT_EQ(r.cloud.scalars[0].name, "intensity");
  EXPECT_EQ(r.cloud.scalars[0].values, (std::vector<float>{100, 200}));
}

// What fuzz_detect found (fuzz/corpus/detect/timeout-585962...): an element without properties
// declaring 5.7e16 records hung the PLY reader; such records hold nothing, so it reads at once.
// A label outside 0-255 (a float label of -60, one of 300, NaN: what fuzz_detect found; casting
// them to a byte was undefined) is saturated; the points are read as they are.
TEST(Ply, LabelsOutsideAByteAreSaturated) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "property float label\nend_header\n1 2 3 -60\n4 5 6 300\n7 8 9 nan\n1 1 1 7.9\n";
  const auto r = sp::readBuffer(text, "labels.ply");
  ASSERT_EQ(r.cloud.labels.size(), 4u);
  EXPECT_EQ(r.cloud.labels[0], 0);
  EXPECT_EQ(r.cloud.labels[1], 255);
  EXPECT_EQ(r.cloud.labels[2], 0);
  EXPECT_EQ(r.cloud.labels[3], 7);
  EXPECT_EQ(r.cloud.points[2].z(), 9.0f);
}

TEST(Ply, AnElementWithoutPropertiesHoldsNothingHoweverMany) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement junk 57277204286161988\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1 2 3\n4 5 6\n";
  const auto r = sp::readBuffer(text, "empty_element.ply");
  ASSERT_EQ(r.cloud.size(), 2u);
  EXPECT_EQ(r.cloud.points[1].z(), 6.0f);
}
