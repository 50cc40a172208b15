#include "hairgraph/strands.h"

#include "hairgraph/node.h"
#include "test_util.h"

#include <cstring>

using namespace hairgraph;

namespace {
Strands sample() {
  Strands s;
  for (int i = 0; i < 5; ++i) {
    std::vector<Eigen::Vector3f> pts;
    for (int k = 0; k < 2 + i * 3; ++k) pts.emplace_back(i + 0.1f * k, -k * 0.5f, 1e3f + i);
    s.add(pts);
  }
  s.add({Eigen::Vector3f(9, 9, 9)});  // a one-point strand
  return s;
}
void expectEqual(const Strands& a, const Strands& b) {
  ASSERT_EQ(a.offsets, b.offsets);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) EXPECT_EQ(a.points[i], b.points[i]);
}
}  // namespace

TEST(Strands, HgsRoundTripAndLayout) {
  detail::TempDir d;
  const Strands s = sample();
  writeStrands(d.file("s.hgs"), s);
  expectEqual(readStrands(d.file("s.hgs")), s);
  const std::string b = readFile(d.file("s.hgs"));
  EXPECT_EQ(std::memcmp(b.data(), "HGSTRND\0", 8), 0);
  EXPECT_EQ(b.size(), 24 + 4 * s.count() + 12 * s.points.size());
  uint32_t c0;
  std::memcpy(&c0, b.data() + 24, 4);
  EXPECT_EQ(c0, 2u);
  Strands empty;
  writeStrands(d.file("e.hgs"), empty);
  EXPECT_EQ(readStrands(d.file("e.hgs")).count(), 0u);
}

TEST(Strands, DamagedHgsIsError) {
  detail::TempDir d;
  const Strands s = sample();
  writeStrands(d.file("s.hgs"), s);
  const std::string b = readFile(d.file("s.hgs"));
  for (size_t keep : {size_t(0), size_t(5), size_t(12), size_t(23), size_t(30), b.size() - 1}) {
    detail::truncateCopy(d.file("s.hgs"), d.file("t.hgs"), keep);
    EXPECT_THROW(readStrands(d.file("t.hgs")), Error) << keep;
  }
  auto patched = [&](size_t at, uint32_t v) {
    std::string c = b;
    std::memcpy(&c[at], &v, 4);
    writeFileAtomic(d.file("p.hgs"), c);
    return d.file("p.hgs");
  };
  EXPECT_THROW(readStrands(patched(8, 2)), Error);                    // version
  EXPECT_THROW(readStrands(patched(12, 0xFFFFFFFF)), Error);          // numStrands huge
  EXPECT_THROW(readStrands(patched(16, 0xFFFFFFF0)), Error);          // numPoints huge
  EXPECT_THROW(readStrands(patched(20, 4)), Error);                   // unknown flag
  EXPECT_THROW(readStrands(patched(24, 3)), Error);                   // counts no longer sum
  EXPECT_THROW(readStrands(patched(24 + 4 * 6, 0x7FC00000)), Error);  // NaN point
  std::string foreign = b;
  foreign[0] = 'X';
  writeFileAtomic(d.file("f.hgs"), foreign);
  EXPECT_THROW(readStrands(d.file("f.hgs")), Error);
  EXPECT_THROW(readStrands(d.file("missing.hgs")), Error);
  for (size_t from : {size_t(8), size_t(20), b.size() / 2}) {
    detail::damageCopy(d.file("s.hgs"), d.file("g.hgs"), from);
    try {
      readStrands(d.file("g.hgs"));  // may pass only if the damage is self-consistent
    } catch (const Error&) {
    }
  }
}

TEST(Strands, PlyRoundTripBinaryAndAscii) {
  detail::TempDir d;
  const Strands s = sample();
  writeStrandsPly(d.file("s.ply"), s);
  expectEqual(readStrandsPly(d.file("s.ply")), s);
  writeFileAtomic(d.file("a.ply"),
                  "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n"
                  "property float z\nelement edge 3\nproperty int vertex1\nproperty int vertex2\n"
                  "end_header\n0 0 0\n1 0 0\n2 0 0\n5 5 5\n6 5 5\n0 1\n1 2\n3 4\n");
  Strands a = readStrandsPly(d.file("a.ply"));
  ASSERT_EQ(a.count(), 2u);
  EXPECT_EQ(a.size(0), 3u);
  EXPECT_EQ(a.size(1), 2u);
  EXPECT_EQ(a.strand(1)[1], Eigen::Vector3f(6, 5, 5));
  detail::truncateCopy(d.file("s.ply"), d.file("t.ply"), readFile(d.file("s.ply")).size() - 3);
  EXPECT_THROW(readStrandsPly(d.file("t.ply")), Error);
  writeFileAtomic(d.file("cyc.ply"),
                  "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                  "property float z\nelement edge 2\nproperty int vertex1\nproperty int vertex2\n"
                  "end_header\n0 0 0\n1 0 0\n0 1\n1 0\n");
  EXPECT_THROW(readStrandsPly(d.file("cyc.ply")), Error);
  writeFileAtomic(d.file("oob.ply"),
                  "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                  "property float z\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n"
                  "end_header\n0 0 0\n1 0 0\n0 7\n");
  EXPECT_THROW(readStrandsPly(d.file("oob.ply")), Error);
  writeFileAtomic(d.file("junk.ply"), "not a ply");
  EXPECT_THROW(readStrandsPly(d.file("junk.ply")), Error);
}
