// dimkit's version, from CMakeLists.txt's project(VERSION) (core/version.cc.in): the one place
// it is written.
#pragma once

namespace dimkit {

const char* Version();  // "0.1.0"

}  // namespace dimkit
