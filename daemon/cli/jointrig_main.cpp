#include "daemon/cli/cli.hpp"

int main(int argc, char** argv) {
  return jointrig::cli::run(argc, argv, JOINTRIG_VERSION);
}
