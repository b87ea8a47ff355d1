#include "server/cli/Commands.h"

#include <iostream>

namespace towerscan::server {

void registerInfoCommand(CLI::App& app, int& exit_code) {
  auto* command = app.add_subcommand("info", "(not built yet)");
  command->callback([&exit_code] {
    std::cerr << "towerscan info: this command is not built yet\n";
    exit_code = kExitFailure;
  });
}

}  // namespace towerscan::server
