// hairgraph-synth: makes a synthetic capture (eight photos of a head with hair + truth).
#include "synth.h"

#include <hairgraph/node.h>

#include <CLI/CLI.hpp>

#include <iostream>

int main(int argc, char** argv) {
  using namespace hairgraph;
  CLI::App app{"hairgraph-synth: render a synthetic capture with its ground truth"};
  SynthOptions o;
  std::string out;
  int seed = 1;
  std::string background = "plain";
  app.add_option("--out", out, "capture folder to write")->required();
  app.add_option("--style", o.style, "procedural hairstyle: short, bob, long, wavy, curly")
      ->capture_default_str();
  app.add_option("--seed", seed, "random seed (same seed, same capture)")->capture_default_str();
  app.add_option("--hair", o.hair_path, "real hair model (.data, .hair, .tfx) instead of a style");
  app.add_option("--head", o.head_path, "head OBJ (cm, Y up, face +Z; default the ICT head)");
  app.add_option("--head-landmarks", o.head_landmarks, "68 vertex indices of the head's landmarks");
  app.add_option("--identity", o.identity, "ICT identity shape N (assets/ict/identity00N.obj)");
  app.add_option("--strands", o.strands, "rendered strands (default: the style's)");
  app.add_option("--width", o.width, "image width")->capture_default_str();
  app.add_option("--height", o.height, "image height")->capture_default_str();
  app.add_option("--views", o.azimuths, "view azimuths in degrees")->capture_default_str();
  app.add_option("--px-per-cm", o.px_per_cm, "pose scale (0: frame automatically)");
  app.add_option("--hair-radius", o.hair_radius_cm, "rendered strand radius, cm")
      ->capture_default_str();
  app.add_option("--supersample", o.render.supersample, "n x n samples per pixel")
      ->capture_default_str();
  app.add_option("--exposure", o.render.exposure, "exposure multiplier")->capture_default_str();
  app.add_option("--noise", o.render.noise, "sensor noise sigma (grey levels)")
      ->capture_default_str();
  app.add_option("--background", background, "plain or textured")->capture_default_str();
  app.add_option("--focal", o.focal_mm,
                 "perspective with this 35mm-equivalent focal length (0: orthographic)");
  app.add_option("--jitter-deg", o.jitter_deg, "camera azimuth/elevation/roll errors, +- degrees");
  app.add_option("--jitter-px", o.jitter_px, "camera centre errors, +- pixels");
  app.add_option("--truth-strands", o.truth_strands, "strands kept in truth/strands.data (0: all)");
  app.add_option("--jpeg-quality", o.jpeg_quality, "JPEG quality")->capture_default_str();
  std::string correct, masks;
  int per_view = 2;
  app.add_option("--correct", correct,
                 "instead of rendering: copy this capture (with truth/) to --out with one more "
                 "round of strokes where the masks of --masks are wrong");
  app.add_option("--masks", masks, "with --correct: a run's stages/masks folder");
  app.add_option("--strokes-per-view", per_view, "with --correct: lines added per view, at most")
      ->capture_default_str();
  bool no_strokes = false, no_shadows = false;
  app.add_flag("--no-strokes", no_strokes, "do not write NNN.strokes.png");
  app.add_flag("--no-shadows", no_shadows, "no hair self-shadowing (faster)");
  CLI11_PARSE(app, argc, argv);
  o.seed = uint64_t(seed);
  o.strokes = !no_strokes;
  o.render.shadows = !no_shadows;
  if (background != "plain" && background != "textured") {
    std::cerr << "hairgraph-synth: --background must be plain or textured\n";
    return 2;
  }
  o.render.textured_background = background == "textured";
  if (!correct.empty()) {
    if (masks.empty()) {
      std::cerr << "hairgraph-synth: --correct needs --masks\n";
      return 2;
    }
    try {
      const CorrectionStats st = correctCapture(
          correct, masks, out, per_view, [](const std::string& s) { std::cerr << s << "\n"; });
      std::cout << "wrote " << out << ": " << st.blue << " blue and " << st.red
                << " red lines added over " << st.regions << " wrong regions\n";
    } catch (const std::exception& e) {
      std::cerr << "hairgraph-synth: " << e.what() << "\n";
      return 1;
    }
    return 0;
  }
  try {
    const SynthStats st =
        makeSyntheticCapture(o, out, [](const std::string& s) { std::cerr << s << std::endl; });
    std::cout << "wrote " << out << ": " << st.strands << " strands, render " << st.render_seconds
              << " s, total " << st.total_seconds << " s\n";
  } catch (const std::exception& e) {
    std::cerr << "hairgraph-synth: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
