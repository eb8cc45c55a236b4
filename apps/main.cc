#include <iostream>

#include "apps/commands.h"
#include "io/atomic_file.h"

int main(int argc, char** argv) {
  dimkit::io::InstallInterruptCleanup();
  return dimkit::apps::RunDimkit(argc, argv, std::cout, std::cerr);
}
