#include <OpenMesh/Core/IO/MeshIO.hh>
#include "hairgraph/paths.h"

#include "hairgraph/mesh.h"
#include "hairgraph/mesh_roots.h"

#include "hairgraph/node.h"
#include "test_util.h"

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

using namespace hairgraph;

TEST(Mesh, ObjQuadsTriangulatedWithNormals) {
  detail::TempDir d;
  writeFileAtomic(d.file("q.obj"),
                  "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
                  "f 1 2 3 4\nf 2 5 6 3\n");
  TriMesh m = readMesh(d.file("q.obj"));
  EXPECT_EQ(m.n_vertices(), 6u);
  EXPECT_EQ(m.n_faces(), 4u);
  for (auto v : m.vertices()) EXPECT_NEAR(m.normal(v)[2], 1.0, 1e-9);
}

TEST(Mesh, RoundTripObjAndPly) {
  detail::TempDir d;
  TriMesh m;
  std::vector<TriMesh::VertexHandle> vh;
  for (int i = 0; i < 4; ++i)
    vh.push_back(m.add_vertex(TriMesh::Point(0.1234567 * i, std::sin(i), 100.0 + i / 3.0)));
  m.add_face(vh[0], vh[1], vh[2]);
  m.add_face(vh[0], vh[2], vh[3]);
  for (int i = 0; i < 4; ++i) m.set_texcoord2D(vh[size_t(i)], TriMesh::TexCoord2D(0.25f * i, 0.5f));
  m.update_normals();
  for (const char* name : {"m.obj", "m.ply"}) {
    writeMesh(d.file(name), m);
    TriMesh r = readMesh(d.file(name));
    ASSERT_EQ(r.n_vertices(), 4u) << name;
    ASSERT_EQ(r.n_faces(), 2u) << name;
    for (int i = 0; i < 4; ++i) {
      const auto a = m.point(vh[size_t(i)]), b = r.point(r.vertex_handle(unsigned(i)));
      // OpenMesh's writers go through float: 1e-5 cm is still far below a voxel.
      EXPECT_LT((a - b).norm(), 1e-5) << name;
      EXPECT_LT((m.normal(vh[size_t(i)]) - r.normal(r.vertex_handle(unsigned(i)))).norm(), 1e-5);
    }
    EXPECT_NEAR(r.texcoord2D(r.vertex_handle(3))[0], 0.75f, 1e-6) << name;
    if (std::string(name) == "m.ply") {
      // Written binary (the posed head is read by three nodes; see writeMesh).
      std::ifstream f(d.file(name), std::ios::binary);
      std::string header((std::istreambuf_iterator<char>(f)), {});
      EXPECT_NE(header.find("format binary_little_endian"), std::string::npos);
    }
  }
}

TEST(Mesh, TemplateHeadReads) {
  const std::string p = std::string(HAIRGRAPH_SOURCE_DIR) + "/assets/ict/head.obj";
  if (!std::ifstream(p)) GTEST_SKIP() << "no " << p;
  TriMesh m = readMesh(p);
  EXPECT_GT(m.n_vertices(), 1000u);
  EXPECT_GT(m.n_faces(), 1000u);
}

TEST(Mesh, BadFilesAreErrors) {
  detail::TempDir d;
  EXPECT_THROW(readMesh(d.file("missing.obj")), Error);
  writeFileAtomic(d.file("empty.obj"), "# nothing\n");
  EXPECT_THROW(readMesh(d.file("empty.obj")), Error);
  writeFileAtomic(d.file("junk.ply"),
                  "ply\nformat binary_little_endian 1.0\nelement vertex 1000\n"
                  "property float x\nend_header\n\x01\x02");
  EXPECT_THROW(readMesh(d.file("junk.ply")), Error);
  // A header cut off before end_header made OpenMesh's reader spin forever.
  writeFileAtomic(d.file("cut.ply"), "ply\nformat ascii 1.0\nelement vertex 3\nend_he");
  EXPECT_THROW(readMesh(d.file("cut.ply")), Error);
  writeFileAtomic(d.file("huge.ply"),
                  "ply\nformat binary_little_endian 1.0\nelement vertex 999999999999\n"
                  "property float x\nend_header\n");
  EXPECT_THROW(readMesh(d.file("huge.ply")), Error);
  writeFileAtomic(d.file("x.xyz"), "1 2 3\n");
  EXPECT_THROW(readMesh(d.file("x.xyz")), Error);
  EXPECT_THROW(writeMesh(d.file("x.xyz"), TriMesh()), Error);
}

// Every prefix of a good mesh file (a download or copy cut short) reads as a mesh or is an
// Error naming the file: never a crash, never a hang.
TEST(Mesh, EveryCutOffFileIsAnErrorOrAMesh) {
  detail::TempDir d;
  TriMesh m;
  TriMesh::VertexHandle v[4];
  for (int k = 0; k < 4; ++k) v[k] = m.add_vertex(TriMesh::Point(k, k * k, 0.5f * k));
  m.add_face(v[0], v[1], v[2]);
  m.add_face(v[0], v[2], v[3]);
  // writeMesh writes binary PLY; other tools write ASCII.
  writeFileAtomic(d.file("good.ascii.ply"),
                  "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                  "property float y\nproperty float z\nelement face 2\n"
                  "property list uchar int vertex_indices\nend_header\n0 0 0\n1 1 0.5\n"
                  "2 4 1\n3 9 1.5\n3 0 1 2\n3 0 2 3\n");
  for (const char* name : {"good.ply", "good.obj", "good.off", "good.ascii.ply"}) {
    if (std::string(name) != "good.ascii.ply") writeMesh(d.file(name), m);
    const std::string bytes = readFile(d.file(name));
    const std::string ext = std::string(name).substr(std::string(name).rfind('.'));
    for (size_t n = 0; n < bytes.size(); ++n) {
      const std::string cut = d.file("cut" + std::to_string(n) + ext);
      writeFileAtomic(cut, bytes.substr(0, n));
      try {
        const TriMesh r = readMesh(cut);
        // PLY and OFF declare their counts, so a cut one must not pass for a smaller mesh
        // (a text file cut in its last line break is whole).
        const bool whole = bytes.find_first_not_of(" \r\n", n) == std::string::npos;
        EXPECT_TRUE((ext == ".obj" && r.n_faces() > 0) || (ext != ".obj" && whole))
            << name << " cut at " << n << " read";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(cut), std::string::npos) << e.what();
      }
    }
  }
}

// The runner runs nodes side by side in one process (fbx beside diffuse, both reading the
// posed head), and OpenMesh's readers and writers are singletons that keep a file's state in
// members: without one lock round them, concurrent reads of different PLYs mixed their
// headers ("cannot read mesh" on a healthy cached head.ply, once).
TEST(Mesh, ConcurrentReadsAndWritesGiveEachFileItsMesh) {
  detail::TempDir d;
  constexpr int kFiles = 48;
  auto grid = [](int n) {
    TriMesh m;
    std::vector<TriMesh::VertexHandle> v;
    for (int y = 0; y <= n; ++y)
      for (int x = 0; x <= n; ++x) v.push_back(m.add_vertex(TriMesh::Point(x, y, n)));
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const int a = y * (n + 1) + x;
        m.add_face(v[a], v[a + 1], v[a + n + 2]);
        m.add_face(v[a], v[a + n + 2], v[a + n + 1]);
      }
    return m;
  };
  for (int round = 0; round < 2; ++round) {
    std::vector<std::string> paths(kFiles);
    for (int i = 0; i < kFiles; ++i)
      paths[i] =
          d.file("m" + std::to_string(round) + "_" + std::to_string(i) + (i % 3 ? ".ply" : ".obj"));
    std::vector<std::thread> threads;
    std::atomic<int> next{0}, wrong{0};
    // Round 0 writes concurrently, round 1 reads concurrently what was written in order.
    if (round == 1)
      for (int i = 0; i < kFiles; ++i) writeMesh(paths[i], grid(2 + i));
    for (int t = 0; t < 8; ++t)
      threads.emplace_back([&] {
        for (int i; (i = next++) < kFiles;) {
          try {
            if (round == 0) writeMesh(paths[i], grid(2 + i));
            const TriMesh m = readMesh(paths[i]);
            if (m.n_faces() != size_t(2 * (2 + i) * (2 + i)) ||
                m.point(m.vertex_handle(0))[2] != float(2 + i))
              ++wrong;
          } catch (const Error&) {
            ++wrong;
          }
        }
      });
    for (auto& t : threads) t.join();
    EXPECT_EQ(wrong.load(), 0) << "round " << round;
  }
}

TEST(Mesh, BuiltInCodeWritesCleanly) {
  // Texcoords and normals never set: no garbage "vt" lines, normals computed.
  detail::TempDir d;
  TriMesh m;
  TriMesh::VertexHandle v[3];
  for (int k = 0; k < 3; ++k) v[k] = m.add_vertex(TriMesh::Point(k, k * k, 0.5));
  m.add_face(v[0], v[1], v[2]);
  writeMesh(d.file("a.obj"), m);
  EXPECT_EQ(readFile(d.file("a.obj")).find("vt "), std::string::npos);
  TriMesh r = readMesh(d.file("a.obj"));
  EXPECT_EQ(r.n_faces(), 1u);
  EXPECT_NEAR(std::abs(r.normal(r.vertex_handle(0))[2]), 1.0, 1e-6);
}

// readMesh parses a file once per process and hands out copies after that: a copy changed by
// its caller leaves the next reader's mesh alone, and a file rewritten in place (a new
// inode, as writeFileAtomic and the cache make it) is read again.
TEST(Mesh, RereadFileGivesItsCurrentMesh) {
  detail::TempDir d;
  const std::string path = d.file("t.obj");
  writeFileAtomic(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  TriMesh a = readMesh(path);
  ASSERT_EQ(a.n_vertices(), 3u);
  a.point(TriMesh::VertexHandle(0)) = TriMesh::Point(5, 5, 5);
  const TriMesh b = readMesh(path);
  EXPECT_EQ(b.point(TriMesh::VertexHandle(0)), TriMesh::Point(0, 0, 0));
  EXPECT_EQ(b.n_faces(), 1u);
  writeFileAtomic(path, "v 0 0 0\nv 2 0 0\nv 0 2 0\nv 2 2 0\nf 1 2 3\nf 2 4 3\n");
  const TriMesh c = readMesh(path);
  EXPECT_EQ(c.n_vertices(), 4u);
  EXPECT_EQ(c.n_faces(), 2u);
  EXPECT_EQ(c.point(TriMesh::VertexHandle(1)), TriMesh::Point(2, 0, 0));
  std::filesystem::remove(path);
  EXPECT_THROW(readMesh(path), Error);
}

// A growth mesh built in code carries no normals: the roots keep the vertex order and get the
// faces' outward unit normals (an octahedron's vertex normals point along its axes); a vertex
// without faces gets +Y.
TEST(MeshRoots, VertexOrderAndUnitNormalsComputedWhenAbsent) {
  TriMesh m;
  const TriMesh::Point p[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  TriMesh::VertexHandle v[7];
  for (int k = 0; k < 6; ++k) v[k] = m.add_vertex(p[k] * 2.0 + TriMesh::Point(3, 4, 5));
  v[6] = m.add_vertex(TriMesh::Point(9, 9, 9));
  const int f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                       {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& t : f) m.add_face(v[t[0]], v[t[1]], v[t[2]]);
  std::vector<Eigen::Vector3d> roots, normals;
  meshRoots(m, roots, normals);
  ASSERT_EQ(roots.size(), 7u);
  ASSERT_EQ(normals.size(), 7u);
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d axis(p[k][0], p[k][1], p[k][2]);
    EXPECT_NEAR((roots[k] - (2 * axis + Eigen::Vector3d(3, 4, 5))).norm(), 0, 1e-12) << k;
    EXPECT_NEAR(normals[k].dot(axis), 1.0, 1e-9) << k;
  }
  EXPECT_EQ(normals[6], Eigen::Vector3d(0, 1, 0));
  // Normals already on the mesh, all non-zero, are kept as they are (only made unit length).
  m.set_normal(v[0], TriMesh::Normal(0, 0, 3));
  m.set_normal(v[6], TriMesh::Normal(0, 0, -2));
  meshRoots(m, roots, normals);
  EXPECT_NEAR(normals[0].z(), 1.0, 1e-12);
  EXPECT_NEAR(normals[6].z(), -1.0, 1e-12);
}
