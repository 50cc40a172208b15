/// @file studio.h
/// @brief `hairgraph studio`: a small HTTP server over one capture folder, serving the stroke
/// editor and capture guide (static files) and a JSON API that checks every upload, writes
/// only the capture's fixed file names and reruns the graph through the runtime.
///
/// API (every mutating request needs the header `X-Hairgraph-Studio: 1`, which a page from
/// another origin cannot send without a CORS preflight that is never granted):
/// ```
/// GET  /api/capture                 views (000..315), which files each has, photo size
/// GET  /api/views/NNN/photo         the photo (NNN.jpg/.jpeg/.png)
/// PUT  /api/views/NNN/photo         body: a JPEG; written as NNN.jpg
/// GET  /api/views/NNN/strokes       NNN.strokes.png
/// PUT  /api/views/NNN/strokes       body: a PNG of the photo's size; written as NNN.strokes.png,
///                                   then segment[NNN] alone reruns; answers the run report
/// GET  /api/views/NNN/overlay       the mask over the photo (<out>/pictures/masks/NNN.png)
/// GET  /api/views/NNN/strands       the strands over the photo (<out>/pictures/strands/NNN.png)
/// POST /api/build                   runs the whole graph in the background (409 if one runs)
/// GET  /api/build                   its per-instance progress and result
/// GET  /api/strands                 the exported guides as JSON polylines (template frame, cm)
/// GET  /api/head.obj                the template head the guides sit on
/// GET  /api/guide.json              the capture guide's outlines: that head seen from each
///                                   azimuth (guide.h)
/// ```
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>

namespace hairgraph::studio {

struct StudioOptions {
  std::string capture;      ///< capture folder (created if missing)
  std::string graph;        ///< graph file; empty = graphs/default.yaml of the sources
  std::string out = "out";  ///< products of the runs
  std::string cache = ".hairgraph/cache";
  std::string web;  ///< static files; empty = tools/studio/web of the sources
  std::string bind = "127.0.0.1";
  int port = 8080;  ///< 0 = any free port
  int jobs = 0;     ///< instances run at once (0 = all cores)
  /// Serve https: with tls_cert and tls_key, or else a self-signed certificate kept in
  /// <cache>/studio-tls/ (made on first use). A phone's browser gives the capture guide the
  /// live camera only over https.
  bool https = false;
  std::string tls_cert, tls_key;  ///< PEM files (both or neither); either implies https
  size_t max_upload_bytes = 32u << 20;
  int max_side = 8192;  ///< longest side of an uploaded image, pixels
  double max_megapixels = 50.0;
};

/// What an image upload's first bytes say: format and size (before EXIF orientation).
struct ImageHeader {
  std::string format;  ///< "png" or "jpeg"
  int width = 0, height = 0;
};
/// Reads PNG (IHDR) and JPEG (first SOF marker) headers; nothing for anything else or a
/// truncated header.
std::optional<ImageHeader> sniffImage(const std::string& bytes);

/// The view ids the studio knows: "000", "045", ..., "315".
bool isViewId(const std::string& id);

/// Thrown for a bad request: an HTTP status and a message for people.
struct HttpError {
  int status;
  std::string message;
};

class Studio {
 public:
  explicit Studio(StudioOptions options);
  ~Studio();
  Studio(const Studio&) = delete;
  Studio& operator=(const Studio&) = delete;

  /// Binds the address and port (port 0: any free one). Returns the port; throws Error.
  int bind();
  /// Serves until stop(); call after bind().
  void serve();
  void stop();
  /// Waits for a background build to finish.
  void waitForBuild();

  const StudioOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hairgraph::studio
