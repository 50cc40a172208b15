// The studio server. Client input never becomes a path: view ids are checked against the
// eight fixed ids and mapped to fixed file names inside the capture folder; uploads are
// sniffed, size-checked and decoded before anything is written, and written atomically.
#include "studio.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <unistd.h>

#include "guide.h"
#include "hairgraph/capture.h"
#include "hairgraph/fs.h"
#include "hairgraph/graph.h"
#include "hairgraph/image.h"
#include "hairgraph/node.h"
#include "hairgraph/paths.h"
#include "hairgraph/plugin.h"
#include "hairgraph/runner.h"
#include "hairgraph/strands.h"
#include "tls.h"

// Last: it pulls in <resolv.h>, whose _res macro breaks Eigen headers included after it.
#include <httplib.h>

namespace fs = std::filesystem;
using nlohmann::json;

namespace hairgraph::studio {

namespace {

const char* const kViews[] = {"000", "045", "090", "135", "180", "225", "270", "315"};
const char* const kPhotoExtensions[] = {".jpg", ".jpeg", ".png", ".JPG", ".JPEG", ".PNG"};
const char* const kCsrfHeader = "X-Hairgraph-Studio";

uint32_t be32(const std::string& b, size_t at) {
  return (uint32_t)(unsigned char)b[at] << 24 | (uint32_t)(unsigned char)b[at + 1] << 16 |
         (uint32_t)(unsigned char)b[at + 2] << 8 | (uint32_t)(unsigned char)b[at + 3];
}
unsigned be16(const std::string& b, size_t at) {
  return (unsigned)(unsigned char)b[at] << 8 | (unsigned)(unsigned char)b[at + 1];
}

std::string sizeText(int w, int h) { return std::to_string(w) + " x " + std::to_string(h); }

std::string bytesText(size_t b) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", b / 1048576.0);
  return buf;
}

void sendJson(httplib::Response& res, const json& j, int status = 200) {
  res.status = status;
  res.set_content(j.dump(), "application/json");
}

void sendFile(httplib::Response& res, const std::string& path, const char* type) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw HttpError{404, fs::path(path).filename().string() + " does not exist yet"};
  res.set_content(readFile(path), type);
  res.set_header("Cache-Control", "no-store");
}

/// One long-lived thread that every run goes through, in order. Nodes keep per-thread state
/// that is costly to build (segment's face detector is a thread_local that takes ~0.7 s of
/// CPU to decode): on one thread it is built by the first save and reused by the next ones,
/// where the server's pool threads would each build their own.
class RunThread {
 public:
  RunThread() : thread_([this] { loop(); }) {}
  ~RunThread() {
    {
      std::lock_guard<std::mutex> l(m_);
      stop_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }
  RunThread(const RunThread&) = delete;
  RunThread& operator=(const RunThread&) = delete;

  /// Queues `task`; the future is ready when it has run.
  std::future<void> post(std::packaged_task<void()> task) {
    std::future<void> f = task.get_future();
    {
      std::lock_guard<std::mutex> l(m_);
      queue_.push_back(std::move(task));
    }
    cv_.notify_one();
    return f;
  }

 private:
  void loop() {
    for (;;) {
      std::packaged_task<void()> task;
      {
        std::unique_lock<std::mutex> l(m_);
        cv_.wait(l, [this] { return stop_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping, nothing left
        task = std::move(queue_.front());
        queue_.pop_front();
      }
      task();
    }
  }
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::packaged_task<void()>> queue_;
  bool stop_ = false;
  std::thread thread_;
};

/// Loopback addresses: only then is the Host header checked (DNS rebinding).
bool isLoopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

/// The names a browser may reach the studio by, for its certificate: loopback, the bound
/// address, this machine's host name and, when bound to all addresses, every interface's
/// address (a phone on the network uses one of those).
std::vector<std::string> hostNames(const std::string& bind) {
  std::vector<std::string> names = {"localhost", "127.0.0.1", "::1", bind};
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) == 0 && host[0]) names.push_back(host);
  if (bind == "0.0.0.0" || bind == "::") {
    ifaddrs* list = nullptr;
    if (::getifaddrs(&list) == 0) {
      for (ifaddrs* a = list; a; a = a->ifa_next) {
        if (!a->ifa_addr) continue;
        const int family = a->ifa_addr->sa_family;
        if (family != AF_INET && family != AF_INET6) continue;
        char text[INET6_ADDRSTRLEN] = {};
        const void* where =
            family == AF_INET
                ? static_cast<const void*>(&reinterpret_cast<sockaddr_in*>(a->ifa_addr)->sin_addr)
                : static_cast<const void*>(
                      &reinterpret_cast<sockaddr_in6*>(a->ifa_addr)->sin6_addr);
        if (inet_ntop(family, where, text, sizeof text)) names.push_back(text);
      }
      ::freeifaddrs(list);
    }
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

}  // namespace

std::optional<ImageHeader> sniffImage(const std::string& b) {
  static const std::string png_magic("\x89PNG\r\n\x1a\n", 8);
  if (b.size() >= 24 && b.compare(0, 8, png_magic) == 0 && b.compare(12, 4, "IHDR") == 0)
    return ImageHeader{"png", (int)std::min<uint32_t>(be32(b, 16), 1u << 30),
                       (int)std::min<uint32_t>(be32(b, 20), 1u << 30)};
  if (b.size() < 4 || (unsigned char)b[0] != 0xFF || (unsigned char)b[1] != 0xD8)
    return std::nullopt;
  // Walk the JPEG segments up to the first start-of-frame.
  size_t at = 2;
  while (at + 4 <= b.size()) {
    if ((unsigned char)b[at] != 0xFF) return std::nullopt;
    unsigned marker = (unsigned char)b[at + 1];
    if (marker == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
      at += 2;
      continue;
    }
    unsigned len = be16(b, at + 2);
    if (len < 2) return std::nullopt;
    bool sof =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (at + 9 > b.size()) return std::nullopt;
      return ImageHeader{"jpeg", (int)be16(b, at + 7), (int)be16(b, at + 5)};
    }
    if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // no frame before the scan
    at += 2 + len;
  }
  return std::nullopt;
}

bool isViewId(const std::string& id) {
  return std::any_of(std::begin(kViews), std::end(kViews), [&](const char* v) { return id == v; });
}

struct Studio::Impl {
  StudioOptions o;
  std::string capture_dir;                  ///< absolute
  std::unique_ptr<httplib::Server> server;  ///< an httplib::SSLServer with https

  /// One run at a time: a stroke save and a build would race on the products.
  std::mutex run_mutex;
  std::mutex build_mutex;  ///< guards build below
  struct NodeState {
    std::string id, state = "waiting", message;
    double fraction = 0.0;
  };
  struct Build {
    std::string state = "idle";  ///< idle, running, done, failed
    std::vector<NodeState> nodes;
    int exit_code = 0;
    double seconds = 0.0;
    std::string log, started;
  } build;
  std::future<void> build_done;  ///< the background build's task
  std::chrono::steady_clock::time_point build_t0;
  std::mutex guide_mutex;
  std::string guide;  ///< /api/guide.json, projected on first use
  RunThread runs;     ///< last member: destroyed (joined) first, while the rest is alive

  explicit Impl(StudioOptions opt) : o(std::move(opt)) {
    if (o.capture.empty()) throw Error("studio: --capture is required");
    if (o.graph.empty()) o.graph = std::string(HAIRGRAPH_SOURCE_DIR) + "/graphs/default.yaml";
    if (o.web.empty()) o.web = std::string(HAIRGRAPH_SOURCE_DIR) + "/tools/studio/web";
    std::error_code ec;
    fs::create_directories(o.capture, ec);
    if (!fs::is_directory(o.capture)) throw Error("studio: cannot use capture folder " + o.capture);
    if (fs::exists(fs::path(o.capture) / "capture.yaml"))
      throw Error("studio: " + o.capture +
                  " has a capture.yaml; the studio works with the default layout only (000.jpg ... "
                  "315.jpg)");
    capture_dir = fs::canonical(o.capture).string();
    if (!fs::is_regular_file(o.graph)) throw Error("studio: no graph file " + o.graph);
    if (!fs::is_regular_file(o.web + "/index.html"))
      throw Error("studio: no web app in " + o.web + " (index.html)");
    server = makeServer();
    routes();
    // Load the graph's plugins now, on the run thread, so that the first save does not pay
    // for it (dlopen with RTLD_NOW of a dozen libraries). Errors show at the first run.
    runs.post(std::packaged_task<void()>([this] {
      try {
        PluginRegistry plugins;
        GraphFile g = GraphFile::parse(o.graph);
        for (const auto& node : g.nodes) plugins.find(node.type);
      } catch (const std::exception&) {
      }
    }));
  }

  /// The capture guide's JSON, projected from the template head on first use (about a
  /// second, mostly reading the mesh; the stroke editor never needs it).
  const std::string& guideText() {
    std::lock_guard<std::mutex> l(guide_mutex);
    if (guide.empty())
      guide = guideJson(
          projectGuide(assetDir() + "/ict/head.obj", assetDir() + "/ict/landmarks_dlib.txt"));
    return guide;
  }

  // ---- files of a view: fixed names only ----
  std::string viewId(const httplib::Request& req) const {
    std::string id = req.matches[1];
    if (!isViewId(id))
      throw HttpError{404, "no view '" + id.substr(0, 40) + "': views are 000, 045, 090, ..., 315"};
    return id;
  }
  std::string photoPath(const std::string& id) const {
    for (const char* ext : kPhotoExtensions) {
      std::string p = capture_dir + "/" + id + ext;
      std::error_code ec;
      if (fs::is_regular_file(p, ec)) return p;
    }
    return "";
  }
  std::string strokesPath(const std::string& id) const {
    return capture_dir + "/" + id + ".strokes.png";
  }
  std::string productPath(const std::string& kind, const std::string& id) const {
    return (fs::path(o.out) / "pictures" / kind / (id + ".png")).string();
  }

  /// Common photo size of the views other than `except` (0 x 0 if none).
  cv::Size otherPhotoSize(const std::string& except) const {
    for (const char* v : kViews) {
      if (except == v) continue;
      std::string p = photoPath(v);
      if (p.empty()) continue;
      try {
        return imageSize(p);
      } catch (const Error&) {
      }
    }
    return {0, 0};
  }

  /// Checks an upload's size, type and dimensions and decodes it. Throws HttpError.
  cv::Mat checkUpload(const std::string& body, const std::string& want,
                      const std::string& what) const {
    if (body.empty()) throw HttpError{400, what + ": the request has no body"};
    if (body.size() > o.max_upload_bytes)
      throw HttpError{413, what + ": " + bytesText(body.size()) + " is more than the " +
                               bytesText(o.max_upload_bytes) + " allowed"};
    auto h = sniffImage(body);
    if (!h || h->format != want)
      throw HttpError{415, what + " must be a " + (want == "png" ? "PNG" : "JPEG") + " image" +
                               (h ? " (got " + h->format + ")" : " (this is not an image)")};
    if (h->width < 16 || h->height < 16 || std::max(h->width, h->height) > o.max_side ||
        (double)h->width * h->height > o.max_megapixels * 1e6)
      throw HttpError{422, what + " is " + sizeText(h->width, h->height) + "; allowed: 16 to " +
                               std::to_string(o.max_side) + " pixels a side, at most " +
                               std::to_string((int)o.max_megapixels) + " megapixels"};
    cv::Mat img = cv::imdecode(cv::Mat(1, (int)body.size(), CV_8UC1, (void*)body.data()),
                               want == "png" ? cv::IMREAD_UNCHANGED : cv::IMREAD_COLOR);
    if (img.empty()) throw HttpError{415, what + ": the " + want + " data cannot be decoded"};
    return img;
  }

  void requireMutationHeader(const httplib::Request& req) const {
    if (req.get_header_value(kCsrfHeader) != "1")
      throw HttpError{
          403, std::string("requests that change files need the header ") + kCsrfHeader + ": 1"};
  }

  RunOptions runOptions() const {
    RunOptions r;
    r.graph = o.graph;
    r.capture = capture_dir;
    r.out = o.out;
    r.cache = o.cache;
    r.jobs = o.jobs;
    r.progress = 0;
    return r;
  }

  static json resultJson(const RunResult& r) {
    json nodes = json::array(), ran = json::array(), cached = json::array(), failed = json::array();
    for (const auto& i : r.instances) {
      if (i.status == "unneeded") continue;
      nodes.push_back(
          {{"id", i.id}, {"status", i.status}, {"seconds", i.seconds}, {"error", i.error}});
      if (i.status == "ran") ran.push_back(i.id);
      if (i.status == "cached") cached.push_back(i.id);
      if (i.status == "failed") failed.push_back(i.id);
    }
    return {{"exit_code", r.exit_code}, {"seconds", r.total_seconds},
            {"nodes", nodes},           {"ran", ran},
            {"cached", cached},         {"failed", failed}};
  }

  // ---- handlers ----
  json captureJson() const {
    json views = json::array(), missing = json::array();
    cv::Size size{0, 0};
    for (const char* v : kViews) {
      std::string photo = photoPath(v);
      std::error_code ec;
      bool has_photo = !photo.empty();
      if (has_photo && size.width == 0) {
        try {
          size = imageSize(photo);
        } catch (const Error&) {
        }
      }
      if (!has_photo) missing.push_back(v);
      views.push_back({{"id", v},
                       {"azimuth", std::stoi(v)},
                       {"photo", has_photo},
                       {"photo_file", has_photo ? fs::path(photo).filename().string() : ""},
                       {"strokes", fs::is_regular_file(strokesPath(v), ec)},
                       {"overlay", fs::is_regular_file(productPath("masks", v), ec)},
                       {"strands", fs::is_regular_file(productPath("strands", v), ec)}});
    }
    return {{"capture", capture_dir},
            {"graph", o.graph},
            {"width", size.width},
            {"height", size.height},
            {"views", views},
            {"missing", missing},
            {"max_upload_bytes", o.max_upload_bytes}};
  }

  void putPhoto(const httplib::Request& req, httplib::Response& res) {
    requireMutationHeader(req);
    std::string id = viewId(req);
    cv::Mat img = checkUpload(req.body, "jpeg", "the photo");
    std::string existing = photoPath(id);
    std::string target = capture_dir + "/" + id + ".jpg";
    if (!existing.empty() && existing != target)
      throw HttpError{409, "view " + id + " already has " + fs::path(existing).filename().string() +
                               "; remove it before uploading " + id + ".jpg"};
    cv::Size other = otherPhotoSize(id);
    if (other.width && (img.cols != other.width || img.rows != other.height))
      throw HttpError{422, "the photo is " + sizeText(img.cols, img.rows) +
                               " but the other views are " + sizeText(other.width, other.height) +
                               " (all photos of a capture share one size)"};
    std::unique_lock<std::mutex> lock(run_mutex, std::try_to_lock);
    if (!lock) throw HttpError{409, "a build is running; upload when it is done"};
    writeFileAtomic(target, req.body);
    sendJson(res, {{"view", id}, {"file", id + ".jpg"}, {"width", img.cols}, {"height", img.rows}});
  }

  void putStrokes(const httplib::Request& req, httplib::Response& res) {
    requireMutationHeader(req);
    std::string id = viewId(req);
    cv::Mat img = checkUpload(req.body, "png", "the strokes");
    std::string photo = photoPath(id);
    if (photo.empty()) throw HttpError{409, "view " + id + " has no photo yet"};
    cv::Size ps = imageSize(photo);
    if (img.cols != ps.width || img.rows != ps.height)
      throw HttpError{422, "the strokes are " + sizeText(img.cols, img.rows) + " but the photo " +
                               fs::path(photo).filename().string() + " is " +
                               sizeText(ps.width, ps.height)};
    std::unique_lock<std::mutex> lock(run_mutex, std::try_to_lock);
    if (!lock) throw HttpError{409, "a build is running; save the strokes when it is done"};
    writeFileAtomic(strokesPath(id), req.body);
    // Only this view's segment instance: everything else stays as the cache has it.
    RunOptions r = runOptions();
    r.only = {"segment[" + id + "]"};
    // One instance: it runs on the run thread itself (no workers), keeping its thread state.
    r.jobs = 1;
    std::ostringstream log;
    RunResult result;
    runs.post(std::packaged_task<void()>([&] { result = runGraph(r, log); })).get();
    json j = resultJson(result);
    j["view"] = id;
    j["strokes"] = id + ".strokes.png";
    j["overlay"] = "/api/views/" + id + "/overlay";
    if (result.exit_code) j["log"] = log.str();
    sendJson(res, j, result.exit_code ? 500 : 200);
  }

  void startBuild(const httplib::Request& req, httplib::Response& res) {
    requireMutationHeader(req);
    std::unique_lock<std::mutex> lock(run_mutex, std::try_to_lock);
    if (!lock) throw HttpError{409, "a run is already going"};
    // The plan gives the list of instances to show before any of them starts.
    std::vector<NodeState> nodes;
    try {
      PluginRegistry plugins;
      Capture capture = Capture::load(capture_dir);
      GraphFile g = GraphFile::parse(o.graph);
      Plan plan = buildPlan(g, plugins, capture);
      for (const auto& i : plan.instances) nodes.push_back({i.id, "waiting", "", 0.0});
    } catch (const Error& e) {
      throw HttpError{422, std::string("cannot build: ") + e.what()};
    }
    const size_t count = nodes.size();
    {
      std::lock_guard<std::mutex> l(build_mutex);
      build = Build{};
      build.state = "running";
      build.nodes = std::move(nodes);
      build_t0 = std::chrono::steady_clock::now();
    }
    // The run owns the run lock until it is done.
    build_done = runs.post(std::packaged_task<void()>([this, run_lock = std::move(lock)]() mutable {
      RunOptions r = runOptions();
      r.on_progress = [this](const std::string& id, const std::string& state, double f,
                             const std::string& msg) {
        std::lock_guard<std::mutex> l(build_mutex);
        for (auto& n : build.nodes)
          if (n.id == id) n = {id, state, msg, f};
      };
      std::ostringstream log;
      RunResult result;
      try {
        result = runGraph(r, log);
      } catch (const std::exception& e) {
        log << "error: " << e.what() << "\n";
        result.exit_code = 2;
      }
      // Free for saves before "done" shows: a client seeing it may save at once.
      run_lock.unlock();
      std::lock_guard<std::mutex> l(build_mutex);
      build.exit_code = result.exit_code;
      build.state = result.exit_code ? "failed" : "done";
      build.seconds = result.total_seconds;
      build.log = log.str();
    }));
    sendJson(res, {{"state", "running"}, {"nodes", count}}, 202);
  }

  json buildJson() {
    std::lock_guard<std::mutex> l(build_mutex);
    json nodes = json::array();
    size_t finished = 0;
    for (const auto& n : build.nodes) {
      nodes.push_back(
          {{"id", n.id}, {"state", n.state}, {"fraction", n.fraction}, {"message", n.message}});
      finished += n.state == "ran" || n.state == "cached" || n.state == "failed";
    }
    double seconds =
        build.state == "running"
            ? std::chrono::duration<double>(std::chrono::steady_clock::now() - build_t0).count()
            : build.seconds;
    json j = {{"state", build.state},        {"nodes", nodes},     {"finished", finished},
              {"total", build.nodes.size()}, {"seconds", seconds}, {"exit_code", build.exit_code}};
    if (build.state == "failed") j["log"] = build.log;
    return j;
  }

  json strandsJson() const {
    std::string path = (fs::path(o.out) / "stages/strands.hgs").string();
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      throw HttpError{404, "no strands yet: build the hair first"};
    Strands s = readStrands(path);
    json strands = json::array();
    for (size_t i = 0; i < s.count(); ++i) {
      json pts = json::array();
      for (size_t k = 0; k < s.size(i); ++k) {
        const Eigen::Vector3f& p = s.strand(i)[k];
        pts.push_back(std::round(p.x() * 1000) / 1000);
        pts.push_back(std::round(p.y() * 1000) / 1000);
        pts.push_back(std::round(p.z() * 1000) / 1000);
      }
      strands.push_back(std::move(pts));
    }
    return {{"units", "cm"}, {"count", s.count()}, {"strands", strands}};
  }

  /// Wraps a handler: HttpError and Error become JSON errors.
  httplib::Server::Handler guarded(
      std::function<void(const httplib::Request&, httplib::Response&)> f) {
    return [f = std::move(f)](const httplib::Request& req, httplib::Response& res) {
      try {
        f(req, res);
      } catch (const HttpError& e) {
        sendJson(res, {{"error", e.message}}, e.status);
      } catch (const std::exception& e) {
        sendJson(res, {{"error", e.what()}}, 500);
      }
    };
  }

  /// Plain http, or https with the user's certificate or the studio's own.
  std::unique_ptr<httplib::Server> makeServer() {
    if (o.tls_cert.empty() != o.tls_key.empty())
      throw Error("studio: --tls-cert and --tls-key go together");
    if (!o.https && o.tls_cert.empty()) return std::make_unique<httplib::Server>();
    o.https = true;
    TlsFiles f{o.tls_cert, o.tls_key};
    if (f.cert.empty()) {
      const std::string dir = o.cache + "/studio-tls";
      f = {dir + "/cert.pem", dir + "/key.pem"};
      ensureSelfSignedCertificate(f, hostNames(o.bind));
      o.tls_cert = f.cert;
      o.tls_key = f.key;
    }
    auto ssl = std::make_unique<httplib::SSLServer>(f.cert.c_str(), f.key.c_str());
    if (!ssl->is_valid())
      throw Error("studio: cannot serve https with certificate " + f.cert + " and key " + f.key +
                  " (unreadable, not PEM, or not a pair)");
    return ssl;
  }

  void routes() {
    auto& s = *server;
    s.set_payload_max_length(o.max_upload_bytes + (1u << 20));
    s.set_file_extension_and_mimetype_mapping("js", "text/javascript");
    s.set_file_extension_and_mimetype_mapping("mjs", "text/javascript");
    // DNS rebinding: a page on another name that resolves to 127.0.0.1 must not reach a
    // loopback-bound studio, so the Host header must be a loopback name.
    s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (!isLoopback(o.bind)) return httplib::Server::HandlerResponse::Unhandled;
      std::string host = req.get_header_value("Host");
      std::string name = host.substr(0, host.rfind(':') == std::string::npos || host.back() == ']'
                                            ? host.size()
                                            : host.rfind(':'));
      if (name.size() > 2 && name.front() == '[' && name.back() == ']')
        name = name.substr(1, name.size() - 2);
      if (isLoopback(name)) return httplib::Server::HandlerResponse::Unhandled;
      sendJson(
          res,
          {{"error", "this studio answers only to localhost (Host: " + host.substr(0, 80) + ")"}},
          403);
      return httplib::Server::HandlerResponse::Handled;
    });
    s.Get("/api/capture",
          guarded([this](const auto&, auto& res) { sendJson(res, captureJson()); }));
    s.Get(
        R"(/api/views/([^/]+)/photo)", guarded([this](const auto& req, auto& res) {
          std::string p = photoPath(viewId(req));
          if (p.empty()) throw HttpError{404, "view " + viewId(req) + " has no photo yet"};
          sendFile(
              res, p,
              sniffImage(readFile(p).substr(0, 65536)).value_or(ImageHeader{"jpeg"}).format == "png"
                  ? "image/png"
                  : "image/jpeg");
        }));
    s.Put(R"(/api/views/([^/]+)/photo)",
          guarded([this](const auto& req, auto& res) { putPhoto(req, res); }));
    s.Get(R"(/api/views/([^/]+)/strokes)", guarded([this](const auto& req, auto& res) {
            sendFile(res, strokesPath(viewId(req)), "image/png");
          }));
    s.Put(R"(/api/views/([^/]+)/strokes)",
          guarded([this](const auto& req, auto& res) { putStrokes(req, res); }));
    s.Get(R"(/api/views/([^/]+)/overlay)", guarded([this](const auto& req, auto& res) {
            sendFile(res, productPath("masks", viewId(req)), "image/png");
          }));
    s.Get(R"(/api/views/([^/]+)/strands)", guarded([this](const auto& req, auto& res) {
            sendFile(res, productPath("strands", viewId(req)), "image/png");
          }));
    s.Post("/api/build", guarded([this](const auto& req, auto& res) { startBuild(req, res); }));
    s.Get("/api/build", guarded([this](const auto&, auto& res) { sendJson(res, buildJson()); }));
    s.Get("/api/strands",
          guarded([this](const auto&, auto& res) { sendJson(res, strandsJson()); }));
    s.Get("/api/guide.json", guarded([this](const auto&, auto& res) {
            res.set_content(guideText(), "application/json");
          }));
    s.Get("/api/head.obj", guarded([](const auto&, auto& res) {
            sendFile(res, assetDir() + "/ict/head.obj", "text/plain");
          }));
    // three.js from the web folder's node_modules (npm ci), so the page works offline.
    std::string three = o.web + "/node_modules/three";
    if (fs::is_directory(three)) s.set_mount_point("/vendor/three", three);
    s.set_mount_point("/", o.web);
    s.set_error_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (!res.body.empty()) return;
      std::string message =
          res.status == 413
              ? "the upload is more than the " + bytesText(o.max_upload_bytes) + " allowed"
          : res.status == 404 ? "no such API: " + req.method + " " + req.path.substr(0, 80)
                              : "bad request (" + std::to_string(res.status) + ")";
      if (req.path.rfind("/api/", 0) == 0 || res.status != 404)
        sendJson(res, {{"error", message}}, res.status);
      else
        res.set_content("not found\n", "text/plain");
    });
  }
};

Studio::Studio(StudioOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Studio::~Studio() { stop(); }

int Studio::bind() {
  auto& o = impl_->o;
  if (o.port == 0) {
    int p = impl_->server->bind_to_any_port(o.bind);
    if (p <= 0) throw Error("studio: cannot bind " + o.bind);
    o.port = p;
  } else if (!impl_->server->bind_to_port(o.bind, o.port)) {
    throw Error("studio: cannot bind " + o.bind + ":" + std::to_string(o.port) + " (in use?)");
  }
  return o.port;
}

void Studio::serve() { impl_->server->listen_after_bind(); }

void Studio::stop() {
  if (impl_->server->is_running()) impl_->server->stop();
}

void Studio::waitForBuild() {
  if (impl_->build_done.valid()) impl_->build_done.wait();
}

const StudioOptions& Studio::options() const { return impl_->o; }

}  // namespace hairgraph::studio
