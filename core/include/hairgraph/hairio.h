/// @file hairio.h
/// @brief Hair models of other tools as Strands: USC-HairSalon `.data`, Cem Yuksel `.hair`,
/// AMD TressFX `.tfx` (version 4, read only). Layouts: /work/shared/notes/formats.md.
///
/// Every reader checks the header against the file size before allocating and rejects
/// negative or inconsistent counts and non-finite coordinates: a damaged or foreign file is
/// an Error naming it, never a crash. Coordinates are returned as stored (these models are
/// in centimetres, Y up).
#pragma once

#include "hairgraph/strands.h"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace hairgraph {

/// USC-HairSalon `.data`: int32 numStrands, then per strand int32 numVertices and float32
/// xyz per vertex (little-endian). Strands with 0 or 1 vertex are kept (the format uses them
/// as placeholders for scalp samples without hair).
Strands readUscData(const std::string& path);
void writeUscData(const std::string& path, const Strands& s);

/// Cem Yuksel's `.hair` with its optional per-point arrays (empty when absent).
struct CyHair {
  Strands strands;
  std::vector<float> thickness;         ///< per point, or empty
  std::vector<float> transparency;      ///< per point, or empty
  std::vector<Eigen::Vector3f> colors;  ///< per point, or empty
  float default_thickness = 1.f, default_transparency = 0.f;
  Eigen::Vector3f default_color = Eigen::Vector3f::Constant(1.f);
  std::string info;  ///< up to 88 characters
};
/// 128-byte header ("HAIR", uint32 numStrands, numPoints, flags, defaultSegments, float
/// defaultThickness, defaultTransparency, float[3] defaultColor, char[88] info), then the
/// arrays whose flags are set: bit0 uint16 segments per strand, bit1 float xyz per point,
/// bit2 thickness, bit3 transparency, bit4 float rgb colours per point.
CyHair readCyHair(const std::string& path);
/// Writes the segments array only when strands differ in length; optional arrays when they
/// hold one value per point. Strands need >= 1 point and <= 65536 points.
void writeCyHair(const std::string& path, const CyHair& hair);

/// AMD TressFX `.tfx` version 4.
struct TfxHair {
  Strands strands;                         ///< numHairStrands strands of numVerticesPerStrand
  int vertices_per_strand = 0;             ///< 4, 8, 16, 32 or 64
  std::vector<float> inverse_mass;         ///< position w per vertex (0 = pinned root vertex)
  std::vector<Eigen::Vector2f> strand_uv;  ///< per strand, or empty when absent
};
/// Header of 160 bytes: float version (4), uint numHairStrands, numVerticesPerStrand,
/// offsetVertexPosition, offsetStrandUV, offsetVertexUV, offsetStrandThickness,
/// offsetVertexColor, uint reserved[32]; positions float4 per vertex, strand after strand;
/// strand UVs float2 per strand. Offsets are from the file start, 0 = absent.
TfxHair readTfx(const std::string& path);

/// Any hair file by extension: .data, .hair, .tfx, .hgs (strands.h), .ply (PLY polylines).
Strands readHairFile(const std::string& path);

}  // namespace hairgraph
