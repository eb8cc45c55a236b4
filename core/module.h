// Loading a module of dimkit's own (a shared library built beside the binary) and its one entry
// point: the dimkit binary loads its commands this way, io/ its PLY / PCD support.
#pragma once

#include <string>
#include <vector>

namespace dimkit {

// dlopen's the first `file` found in `dirs` (the running binary's folder is tried first) and
// returns `symbol` from it. Error naming the file (or every place tried) otherwise.
void* LoadModuleSymbol(const std::string& file, const char* symbol, const std::vector<std::string>& dirs = {});

}  // namespace dimkit
