// Landmarks YAML file form.
#include "hairgraph/landmarks.h"

#include "hairgraph/fs.h"
#include "yaml_util.h"

namespace hairgraph {

Landmarks readLandmarks(const std::string& path) {
  using namespace detail;
  const YAML::Node root = loadYaml(path);
  checkVersion(root, path);
  Landmarks lm;
  if (root["view"]) lm.view = getString(root["view"], path, "view");
  lm.confidence = getNumberOr(root, "confidence", 1.0, path, "confidence");
  if (lm.confidence < 0 || lm.confidence > 1)
    throw Error(path + ": field 'confidence' must be in [0, 1]");
  const YAML::Node pts = root["points"];
  if (!pts || !pts.IsSequence()) throw Error(path + ": field 'points' is missing or not a list");
  if (pts.size() != 68)
    throw Error(path + ": field 'points' has " + std::to_string(pts.size()) +
                " points, expected 68");
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto xy = getNumbers(pts[i], 2, path, "points[" + std::to_string(i) + "]");
    lm.points.emplace_back(xy[0], xy[1]);
  }
  return lm;
}

void writeLandmarks(const std::string& path, const Landmarks& lm) {
  if (lm.points.size() != 68)
    throw Error(path + ": landmarks must have 68 points, not " + std::to_string(lm.points.size()));
  YAML::Emitter e;
  detail::setupEmitter(e);
  e << YAML::BeginMap << YAML::Key << "version" << YAML::Value << 1;
  e << YAML::Key << "view" << YAML::Value << YAML::DoubleQuoted << lm.view;
  e << YAML::Key << "confidence" << YAML::Value << lm.confidence;
  e << YAML::Key << "points" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : lm.points)
    e << YAML::Flow << YAML::BeginSeq << p.x() << p.y() << YAML::EndSeq;
  e << YAML::EndSeq << YAML::EndMap;
  writeFileAtomic(path, std::string(e.c_str()) + "\n");
}

}  // namespace hairgraph
