// flexarm-bridge: every topic of a running experiment, live, to Foxglove or Lichtblick (the
// Foxglove WebSocket protocol, foxglove.websocket.v1) and to a browser (HTTP), on one port.
//
//   flexarm-bridge [--bind ADDR] [--port P] [--web-root DIR] [--npm-dir DIR]
//                  [--iterations K] [--max-clients N] [--max-client-buffer BYTES] [common options:
//                  --domain,
//                  --log-level,
//                  --security-dir, --profile, --participant-profile, ...]
//
// Reads with DDS only (secured: the subscribe-only identity "monitor"); never writes a topic.
// serverInfo's metadata gives what no topic carries: iterations (K, default the config's
// ilc.iterations), last_trial, ilc.law, sample_time and reference.final_angle, .rest_before,
// .accel_time, .duration of --config, which the page draws e_k against.
// docs/bridge.md says what it advertises, how it treats slow and bad clients, and its numbers.
// Exit status 0 when stopped (SIGINT, SIGTERM), 2 for a bad command line, 1 when DDS or the
// port cannot be set up.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <map>
#include <string>

#include "bridge/bridge_node.hpp"
#include "config/experiment_config.hpp"

namespace {

// What a viewer needs and no topic carries: K and the last trial's number (2K with adjoint
// trials), the sample time and the reference that e_k is measured against (config: reference).
std::map<std::string, std::string> serverMetadata(const flexarm::ExperimentConfig& cfg,
                                                  int iterations) {
  const int K = iterations >= 0 ? iterations : cfg.ilc.iterations;
  auto number = [](double v) { return fmt::format("{}", v); };  // shortest round trip
  return {{"iterations", std::to_string(K)},
          {"last_trial", std::to_string(flexarm::lastTrialNumber(cfg.ilc.law, K))},
          {"ilc.law", flexarm::ilcLawName(cfg.ilc.law)},
          {"sample_time", number(cfg.sample_time)},
          {"reference.final_angle", number(cfg.reference.final_angle)},
          {"reference.rest_before", number(cfg.reference.rest_before)},
          {"reference.accel_time", number(cfg.reference.accel_time)},
          {"reference.duration", number(cfg.reference.duration)}};
}

}  // namespace

int main(int argc, char** argv) {
  flexarm::bridge::BridgeServerOptions server;
  std::string npm_dir = FLEXARM_NPM_DIR;
  std::string web_root = FLEXARM_BRIDGE_WEB_ROOT;
  int iterations = -1;  // -1: the config's
  return flexarm::node::runService(
      argc, argv, "bridge",
      [&](CLI::App& app) {
        app.add_option("--bind", server.bind_address,
                       "address to listen on (0.0.0.0: every "
                       "interface)")
            ->capture_default_str();
        app.add_option("--port", server.port, "TCP port of WebSocket and HTTP")
            ->capture_default_str();
        app.add_option("--web-root", web_root, "files served over HTTP (GET / is index.html)")
            ->capture_default_str();
        app.add_option("--npm-dir", npm_dir,
                       "tools/lab deps' npm folder: GET /vendor/F serves "
                       "node_modules/uplot/dist/F")
            ->capture_default_str();
        app.add_option("--iterations", iterations,
                       "K of the experiment, for serverInfo's metadata (default: the config's "
                       "ilc.iterations)")
            ->check(CLI::NonNegativeNumber);
        app.add_option("--max-clients", server.max_clients,
                       "WebSocket clients at once; the next handshake is refused (HTTP 503)")
            ->check(CLI::PositiveNumber)
            ->capture_default_str();
        app.add_option("--max-client-buffer", server.max_client_buffer_bytes,
                       "bytes a client may leave unread before its messages are dropped")
            ->check(CLI::PositiveNumber)
            ->capture_default_str();
      },
      [&](const flexarm::node::ServiceOptions& options) {
        namespace fs = std::filesystem;
        server.metadata = serverMetadata(options.config, iterations);
        server.web_root = web_root;
        server.vendor_dir = fs::path(npm_dir) / "node_modules" / "uplot" / "dist";
        if (!fs::is_directory(server.web_root))
          spdlog::warn("--web-root {} is not a directory: HTTP answers 404", web_root);
        if (!fs::is_directory(server.vendor_dir))
          spdlog::warn("{} is missing (tools/lab deps installs it): /vendor/ answers 404",
                       server.vendor_dir.string());
        flexarm::bridge::BridgeNode node(options, server);
        spdlog::info(
            "serving ws://{}:{} (Foxglove WebSocket, {}) and http://{}:{}/ from {}, "
            "DDS domain {}{}",
            server.bind_address, node.port(), flexarm::bridge::kSubprotocol, server.bind_address,
            node.port(), web_root, options.domain_id,
            options.security_dir.empty() ? "" : ", secured as monitor");
        return node.run();
      });
}
