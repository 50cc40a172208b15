/// @file core_module.h
/// @brief Loading the modules that sit next to libhairgraph_core.so (private to core).
///
/// Libraries that bind hundreds of symbols when loaded (OpenImageIO, OpenVDB) are kept out of
/// core's own dependencies: core opens the module that uses them on first need, so a plugin
/// that never reads such a file never pays for them.
#pragma once

#include <string>

namespace hairgraph::detail {

/// dlopen of `file` (e.g. "libhairgraph_vdb.so") from core's folder, once per process; the
/// handle, or throws Error saying what the module is `for_what`.
void* coreModule(const std::string& file, const std::string& for_what);
/// dlsym that throws Error naming the module and the symbol.
void* coreModuleSymbol(void* handle, const std::string& file, const char* symbol);

}  // namespace hairgraph::detail
