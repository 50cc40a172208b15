// The parts of the CLI that need the image and geometry libraries (`studio`, `run --eval`),
// as a module the CLI loads only for them: `hairgraph run` itself links the runtime alone
// and starts in milliseconds.
#include <filesystem>
#include <iostream>

#include "eval.h"
#include "extras.h"
#include "hairgraph/fs.h"
#include "studio.h"

namespace hairgraph {
namespace {

int studioMain(const studio::StudioOptions& o) {
  studio::Studio server(o);
  int port = server.bind();
  std::string host = o.bind.find(':') != std::string::npos ? "[" + o.bind + "]" : o.bind;
  const std::string scheme = server.options().https ? "https" : "http";
  if (server.options().https && o.tls_cert.empty())
    std::cout << "studio: self-signed certificate " << server.options().tls_cert
              << " (browsers warn once; accept it to use the phone's camera)" << std::endl;
  std::cout << "studio: serving " << o.capture << " on " << scheme << "://" << host << ":" << port
            << "/ (editor) and /capture.html (capture guide); Ctrl+C stops" << std::endl;
  server.serve();
  return 0;
}

// After a successful run on a synthetic capture: score the products against its truth/
// (the same figures as hairgraph-eval), print the table, keep it as OUT/eval.json.
int evaluateRun(const RunOptions& opt) {
  const std::string truth = opt.capture + "/truth";
  if (!std::filesystem::is_directory(truth)) {
    std::cerr << "eval: " << opt.capture << " has no truth/ folder (only synthetic captures do); "
              << "nothing to score\n";
    return 0;
  }
  eval::Options e;
  e.truth_dir = truth;
  e.result_dir = opt.out;
  const eval::Report r = eval::evaluate(e);
  std::cout << eval::toTable(r);
  const std::string json = opt.out + "/eval.json";
  writeFileAtomic(json, eval::toJson(r));
  std::cerr << "eval: figures in " << json << "\n";
  return 0;
}

template <typename F>
int guarded(F f) {
  try {
    return f();
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace
}  // namespace hairgraph

HAIRGRAPH_EXTRAS_EXPORT int hairgraph_cli_studio(const hairgraph::studio::StudioOptions* o) {
  return hairgraph::guarded([&] { return hairgraph::studioMain(*o); });
}

HAIRGRAPH_EXTRAS_EXPORT int hairgraph_cli_eval(const hairgraph::RunOptions* o) {
  return hairgraph::guarded([&] { return hairgraph::evaluateRun(*o); });
}
