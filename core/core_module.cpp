// Modules next to libhairgraph_core.so (core_module.h).
#include "core_module.h"

#include "hairgraph/node.h"

#include <dlfcn.h>

#include <filesystem>
#include <map>
#include <mutex>

namespace hairgraph::detail {

void* coreModule(const std::string& file, const std::string& for_what) {
  static std::mutex m;
  static std::map<std::string, void*> handles;
  std::lock_guard<std::mutex> lock(m);
  auto it = handles.find(file);
  if (it != handles.end()) return it->second;
  // The modules sit next to hairgraph_core (build/lib, or the install's lib folder).
  Dl_info self{};
  std::string dir = ".";
  if (dladdr(reinterpret_cast<void*>(&coreModule), &self) && self.dli_fname)
    dir = std::filesystem::path(self.dli_fname).parent_path().string();
  const std::string lib = dir + "/" + file;
  void* h = dlopen(lib.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    const char* why = dlerror();
    throw Error("cannot load " + lib + " (" + for_what + "): " + (why ? why : "?"));
  }
  return handles[file] = h;
}

void* coreModuleSymbol(void* handle, const std::string& file, const char* symbol) {
  void* s = dlsym(handle, symbol);
  if (!s) throw Error(file + " does not export " + symbol + "()");
  return s;
}

}  // namespace hairgraph::detail
