#include "server/cli/Commands.h"

#include <iostream>

namespace towerscan::server {

void registerServeCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand("serve", "(not built yet)");
  command->callback([&exit_code] {
    std::cerr << "towerscan serve: this command is not built yet\n";
    exit_code = kExitFailure;
  });
}

}  // namespace towerscan::server
