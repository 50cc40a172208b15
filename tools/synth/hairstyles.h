/// @file hairstyles.h
/// @brief The synthetic head (template frame, cm) and procedural hairstyles grown on its scalp.
#pragma once

#include <hairgraph/strands.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace hairgraph {

/// A head mesh in the template frame (cm, Y up, face +Z) with what the synthesiser needs.
struct SynthHead {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3f> normals;    ///< area-weighted vertex normals
  std::vector<Eigen::Vector3i> triangles;  ///< the triangles that are rendered
  std::vector<int> scalp_triangles;        ///< indices into triangles: where hair grows
  std::vector<int> landmark_vertices;      ///< 68 vertex indices (empty if unknown)
  /// Triangles [eye_begin, eye_end) are the ICT eyeballs (centres in eye_centres).
  size_t eye_begin = 0, eye_end = 0;
  std::vector<Eigen::Vector3f> eye_centres;
  /// Triangles from here on are clothing (a torso added below an open bust), not the head.
  size_t cloth_begin = 0;
  std::string source;  ///< file it was read from

  /// Axis-aligned bounds of the rendered triangles.
  Eigen::Vector3f boundsMin() const;
  Eigen::Vector3f boundsMax() const;
};

/// Reads an OBJ head (v/f lines; polygons fanned into triangles; vertex order kept, so the
/// ICT landmark indices stay valid). For the ICT topology (>= 11248 vertices and
/// `ict_ranges`), only the face and head-and-neck ranges [0, 11247] are rendered and the
/// scalp is picked from them by position (the eyeballs [21451, 24590] are rendered too) (above the
/// hairline, not the face, ears or neck); for another head the scalp is picked by the same position
/// rule on all triangles. `landmarks_path` (optional, "" = none): whitespace-separated 68 vertex
/// indices.
SynthHead loadSynthHead(const std::string& obj_path, const std::string& landmarks_path,
                        bool ict_ranges = true);

/// Closes an open bust: the boundary loop below `below_y` is extruded `depth` cm down as a
/// torso (clothing triangles after cloth_begin), so long hair drapes on it and the inside
/// of the bust is never seen.
void addTorso(SynthHead& head, float below_y, float depth);

/// Parameters of a procedural hairstyle (all lengths in cm).
struct HairStyle {
  std::string name = "bob";
  float length = 28.f;         ///< arc length of a strand before cut
  float length_jitter = 0.1f;  ///< relative per-strand length variation
  float cut_y = -1e9f;         ///< blunt cut: a strand ends when its y drops below this...
  float cut_slope_z = 0.f;     ///< ... + cut_slope_z * z (A-line: lower in front)
  float gravity = 0.35f;       ///< bend toward -Y per cm of growth
  float lift = 0.35f;          ///< initial weight of the scalp normal in the direction
  float volume = 1.2f;         ///< maximum distance of the hair layer from the scalp
  float parting_x = 2.5f;      ///< x of the parting line (cm); hair combs away from it
  float back_comb = 1.4f;      ///< how much the front hair is combed toward the back
  float wave_amp = 0.f;        ///< wave / curl radius
  float wave_len = 4.f;        ///< wave / curl period along the strand
  bool helix = false;          ///< curls (helix) instead of planar waves
  bool face_clear = false;     ///< keep hair out of a box in front of the face
  float frizz = 0.03f;         ///< per-strand random displacement
  float clump = 0.5f;          ///< pull of a strand toward its guide near the tip (0..1)
  Eigen::Vector3f colour{0.16f, 0.085f, 0.04f};  ///< linear RGB of the hair
  float colour_jitter = 0.15f;                   ///< relative per-strand brightness variation
  float step = 0.4f;                             ///< segment length of the output strands
  int guides = 1200;                             ///< simulated guide strands
  int strands = 40000;  ///< rendered strands (interpolated from the guides)
};

/// The named styles: short, bob, long, wavy, curly. Throws Error for an unknown name.
HairStyle hairStyleByName(const std::string& name);
std::vector<std::string> hairStyleNames();

/// Signed distance to the head (cm; > 0 outside), sampled on a grid built with Embree's
/// closest-point queries. Used to keep hair out of the head.
class HeadDistance {
 public:
  explicit HeadDistance(const SynthHead& head, float voxel = 0.25f, float band = 4.f);
  ~HeadDistance();
  HeadDistance(const HeadDistance&) = delete;
  HeadDistance& operator=(const HeadDistance&) = delete;
  /// Trilinear signed distance; `band` outside the grid.
  float distance(const Eigen::Vector3f& p) const;
  /// Unit gradient (outward direction).
  Eigen::Vector3f gradient(const Eigen::Vector3f& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Grows a hairstyle on the head's scalp. Deterministic for (head, style, seed).
/// Strands are in the template frame, root first, with style.step spaced points.
/// `per_strand_colour` (optional) receives one linear RGB colour per strand.
Strands growHairstyle(const SynthHead& head, const HeadDistance& sdf, const HairStyle& style,
                      uint64_t seed, std::vector<Eigen::Vector3f>* per_strand_colour = nullptr);

namespace detail {
/// Small deterministic RNG (splitmix64 / xoshiro-like), so captures do not depend on the
/// standard library's distributions.
struct Rng {
  uint64_t s;
  explicit Rng(uint64_t seed) : s(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  float uniform() { return float(next() >> 40) * (1.0f / 16777216.0f); }  ///< [0, 1)
  float uniform(float a, float b) { return a + (b - a) * uniform(); }
  float normal();  ///< standard normal (Box-Muller)
};
/// True if a template-frame point is on the scalp (above the hairline, not face/ears/neck).
bool onScalp(const Eigen::Vector3f& p);
}  // namespace detail

}  // namespace hairgraph
