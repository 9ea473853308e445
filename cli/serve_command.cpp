// glint serve: the command line of the server (server/serve.h does the work).
#include <filesystem>
#include <iostream>
#include <sstream>

#include "args.h"
#include "commands.h"
#include "glint/server/serve.h"

namespace glint::cli {

namespace {

int usage(const std::string& option, const std::string& message) {
  std::cerr << "glint serve: " << option << ": " << message << "\n";
  return 2;
}

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ','))
    if (!part.empty()) out.push_back(part);
  return out;
}

}  // namespace

int runServe(const std::vector<std::string>& argv) {
  auto args =
      Args::parse(argv,
                  {"--host", "--port", "--ws-port", "--data", "--web", "--origin",
                   "--public-ws-url", "--ops-per-second", "--max-clients", "--evict-after",
                   "--store", "--node-id", "--advertise-url", "--advertise-ws-url", "--lease-ms"},
                  {"--help"});
  if (!args) return usage(args.problems()[0].pointer, args.problems()[0].message);
  if (args->flag("--help")) {
    std::cout << "usage: glint serve [--host 127.0.0.1] [--port 8080] [--ws-port 8081]\n"
                 "         [--data ./glint-data] [--web DIR] [--origin URL[,URL...]]\n"
                 "         [--public-ws-url URL] [--ops-per-second N] [--max-clients N]\n"
                 "         [--evict-after SECONDS] [--store DIR|postgresql://...]\n"
                 "         [--node-id NAME] [--advertise-url URL] [--advertise-ws-url URL]\n"
                 "         [--lease-ms 3000]\n"
                 "REST and the studio on --port, the WebSocket on --ws-port (path /ws); see\n"
                 "docs/protocol.md and docs/deploy.md. Loopback by default: put a reverse proxy\n"
                 "(docker/) in front for anything public. A document nobody has open leaves\n"
                 "memory after --evict-after seconds (default 60). --store postgresql://...\n"
                 "makes this server a node of a cluster sharing that database (docs/deploy.md).\n";
    return 0;
  }
  if (!args->positionals().empty())
    return usage(args->positionals()[0], "serve takes no positional arguments");
  server::ServeOptions options;
  if (auto v = args->value("--host")) options.host = *v;
  for (const auto& [name, target] :
       {std::pair{"--port", &options.port}, {"--ws-port", &options.wsPort}}) {
    if (!args->has(name)) continue;
    auto port = args->integer(name, 0, 65535);
    if (!port) return usage(name, port.problems()[0].message);
    *target = static_cast<int>(port.value());
  }
  if (auto v = args->value("--data")) options.dataDir = *v;
  if (auto v = args->value("--origin")) options.origins = splitList(*v);
  if (auto v = args->value("--public-ws-url")) options.publicWsUrl = *v;
  if (args->has("--ops-per-second")) {
    auto rate = args->integer("--ops-per-second", 1, 100000);
    if (!rate) return usage("--ops-per-second", rate.problems()[0].message);
    options.limits.opsPerSecond = static_cast<double>(rate.value());
    options.limits.opsBurst = 2.0 * static_cast<double>(rate.value());
  }
  if (args->has("--max-clients")) {
    auto clients = args->integer("--max-clients", 1, 256);
    if (!clients) return usage("--max-clients", clients.problems()[0].message);
    options.limits.maxClientsPerDocument = static_cast<int>(clients.value());
  }
  if (args->has("--evict-after")) {
    auto seconds = args->integer("--evict-after", 0, 86400);
    if (!seconds) return usage("--evict-after", seconds.problems()[0].message);
    options.evictAfter = std::chrono::seconds(seconds.value());
  }
  if (auto v = args->value("--store")) options.store = *v;
  if (auto v = args->value("--node-id")) {
    const bool plain = !v->empty() && v->size() <= 64 &&
                       v->find_first_not_of(
                           "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                           "0123456789-_.") == std::string::npos;
    if (!plain) return usage("--node-id", "1 to 64 letters, digits, '-', '_' or '.'");
    options.nodeId = *v;
  }
  for (const auto& [name, target] : {std::pair{"--advertise-url", &options.advertiseUrl},
                                     {"--advertise-ws-url", &options.advertiseWsUrl}}) {
    auto v = args->value(name);
    if (!v) continue;
    const bool web = v->starts_with("http://") || v->starts_with("https://") ||
                     v->starts_with("ws://") || v->starts_with("wss://");
    if (!web || v->find(' ') != std::string::npos)
      return usage(name, "an http(s):// or ws(s):// URL without spaces");
    *target = v->ends_with('/') ? v->substr(0, v->size() - 1) : *v;
  }
  if (args->has("--lease-ms")) {
    auto ms = args->integer("--lease-ms", 500, 600000);
    if (!ms) return usage("--lease-ms", ms.problems()[0].message);
    options.lease = std::chrono::milliseconds(ms.value());
  }
  if (auto v = args->value("--web")) {
    if (!std::filesystem::is_directory(*v)) return usage("--web", "not a folder: " + *v);
    options.webDir = *v;
  } else if (std::filesystem::is_directory(GLINT_WEB_DIR)) {
    options.webDir = GLINT_WEB_DIR;
  }
  return server::runServer(options);
}

}  // namespace glint::cli
