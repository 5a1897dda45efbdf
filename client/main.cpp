// granular: the command-line client of the study service (docs/client.md). Each sub-command is
// registered by the file of its concern; main parses, connects and maps errors to exit codes
// (client/rpc_error.hpp).
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <optional>

#include "client/campaign_command.hpp"
#include "client/command.hpp"
#include "client/connection.hpp"
#include "client/frame_commands.hpp"
#include "client/report_command.hpp"
#include "client/result_commands.hpp"
#include "client/rpc_error.hpp"
#include "client/safe_output.hpp"
#include "client/study_commands.hpp"
#include "client/watch_command.hpp"

int main(int argc, char** argv) {
  using namespace granular::client;
  // Logs go to stderr so stdout stays machine-readable; SPDLOG_LEVEL=debug for more.
  spdlog::set_default_logger(spdlog::stderr_color_mt("granular"));
  spdlog::cfg::load_env_levels();

  // Whatever is printed, control characters in the data are shown, not obeyed.
  const ControlFreeStream safe_out(std::cout), safe_err(std::cerr);
  CLI::App app{"granular: client of the granular study service"};
  app.require_subcommand(1);
  // --server and --timeout also after the sub-command ("granular list --server h:1").
  app.fallthrough();
  std::optional<std::string> server;
  double timeout_s = 30.0;
  app.add_option("--server", server,
                 "Server address HOST:PORT (default: $GRANULAR_SERVER, else " +
                     std::string(kDefaultServer) + ")");
  app.add_option("--timeout", timeout_s, "Seconds to wait for each call's answer (default 30)")
      ->check(CLI::Range(0.001, 1e6));

  std::string token_file, tls_ca;
  app.add_option("--token-file", token_file,
                 "File holding the token (default: $GRANULAR_TOKEN_FILE, or the token in "
                 "$GRANULAR_TOKEN)");
  app.add_option("--tls-ca", tls_ca,
                 "CA certificate (PEM) to check the server's TLS certificate (default: "
                 "$GRANULAR_TLS_CA); without one the channel is plaintext");

  Commands commands;
  register_study_commands(app, commands);
  register_watch_command(app, commands);
  register_result_commands(app, commands);
  register_frame_commands(app, commands);
  register_campaign_command(app, commands);
  register_report_command(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Help and version exit 0; any other command-line error is a bad request: exit 2.
    return app.exit(e) == 0 ? 0 : kExitBadRequest;
  }

  std::string address;
  try {
    const auto timeout = std::chrono::milliseconds(std::llround(timeout_s * 1000.0));
    for (const Command& command : commands)
      if (command.app->parsed() && command.offline && command.offline()) {
        Connection none("127.0.0.1:1", timeout);  // never dialled
        return command.run(none, std::cout, std::cerr);
      }
    address = resolve_address(server, std::getenv(kServerEnv));
    granular::access::ClientSecurity security;
    try {
      security = granular::access::client_security(token_file, tls_ca);
    } catch (const std::runtime_error& e) {
      throw ClientError(kExitBadRequest, e.what());
    }
    Connection connection(address, timeout, security);
    for (const Command& command : commands)
      if (command.app->parsed()) return command.run(connection, std::cout, std::cerr);
    return kExitFailure;  // unreachable: require_subcommand(1)
  } catch (const RpcError& e) {
    std::cout.flush();
    std::cerr << render_status(e.status(), address);
    return exit_code_for(e.status().error_code());
  } catch (const ClientError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return e.exit_code();
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitFailure;
  }
}
