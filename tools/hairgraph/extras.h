/// @file extras.h
/// @brief The CLI's heavy subcommands (`studio`, `run --eval`), in a module loaded on demand.
///
/// build/lib/hairgraph/hairgraph-extras.so exports these two C functions; each returns the
/// process exit code and prints its own errors.
#pragma once

#include "hairgraph/runner.h"
#include "studio.h"

#define HAIRGRAPH_EXTRAS_EXPORT extern "C" __attribute__((visibility("default")))

HAIRGRAPH_EXTRAS_EXPORT int hairgraph_cli_studio(const hairgraph::studio::StudioOptions* o);
HAIRGRAPH_EXTRAS_EXPORT int hairgraph_cli_eval(const hairgraph::RunOptions* o);
