// basintwin: the remote CLI of a BasinTwin server (issue 7, docs/cli.md).
#include "client-cli/commands.hpp"

int main(int argc, char** argv) {
  return basintwin::cli::run_cli(argc, argv, basintwin::cli::process_io());
}
