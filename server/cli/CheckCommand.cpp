#include "server/cli/Commands.h"

#include <iostream>

namespace towerscan::server {

void registerCheckCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand("check", "(not built yet)");
  command->callback([&exit_code] {
    std::cerr << "towerscan check: this command is not built yet\n";
    exit_code = kExitFailure;
  });
}

}  // namespace towerscan::server
