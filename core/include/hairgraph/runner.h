/// @file runner.h
/// @brief Running a plan: cache lookups, parallel execution of what is not cached, progress,
/// the summary table, the JSON report, copying products into --out; and `explain`.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "hairgraph/cache.h"
#include "hairgraph/graph.h"

namespace hairgraph {

struct RunOptions {
  std::string graph;        ///< graph file
  std::string capture;      ///< capture folder
  std::string out = "out";  ///< products (outputs: section) and pictures/
  std::string cache = ".hairgraph/cache";
  std::string report;              ///< JSON report path, or empty
  int jobs = 0;                    ///< 0 = hardware concurrency
  std::vector<std::string> force;  ///< node names or instance ids to rerun
  std::vector<std::string> sets;   ///< node.param=value
  int progress = -1;               ///< -1 auto (TTY), 0 plain lines, 1 rewrite in place
  /// Node names or instance ids: run only these and what they need (empty = everything).
  /// Products whose producer did not take part are left as they are.
  std::vector<std::string> only;
  /// Called from the worker threads as instances go: state "running" (fraction 0..1 and
  /// the node's message), then "ran", "cached" or "failed" (message = the error).
  std::function<void(const std::string& id, const std::string& state, double fraction,
                     const std::string& message)>
      on_progress;
};

struct InstanceResult {
  std::string id, type, view;
  /// "ran", "cached", "failed", "skipped" (not started after a failure), "unneeded" (left out
  /// by RunOptions::only)
  std::string status;
  double seconds = 0.0;
  std::string key;
  std::string error;
  std::vector<std::string> warnings;
  /// Seconds from the run's start to this instance's start (where a serial chain waits).
  double start_seconds = 0.0;
};

struct RunResult {
  int exit_code = 0;  ///< 0 ok, 1 a node failed, 2 bad graph, capture or options
  double total_seconds = 0.0;
  std::vector<InstanceResult> instances;
};

/// Loads graph and capture, validates, runs. Messages go to `log` (progress, errors,
/// the summary table). Never throws for bad input: see exit_code.
RunResult runGraph(const RunOptions& options, std::ostream& log);

/// For each instance: whether it would run and why. Returns an exit code like runGraph.
int explainGraph(const RunOptions& options, std::ostream& out);

/// The --report JSON for a result.
std::string reportJson(const RunResult& result);

}  // namespace hairgraph
