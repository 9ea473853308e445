// glint: the command-line entry point. Subcommands live in commands.cpp.
#include <iostream>
#include <string>
#include <vector>

#include "commands.h"

namespace {

constexpr const char* kUsage = R"(usage: glint <command> [options]

commands:
  fit --points STROKE.json [--controls N] [--samples M] [--solver S] [--open]
      [--arc A0,A1 --doc DOC.json --config K]
        fit a polar curve to a stroke (JSON array of [x, y] in sketching-plane coordinates);
        with --arc, re-fit only that arc (radians, counter-clockwise) of configuration K
  eval DOC.json --normal x,y,z --tangent x,y,z --light x,y,z --view x,y,z
        the reference evaluator's highlight, shaded colour, blend weights and plane coordinates
  check DOC.json...
        validate documents; every problem is printed with its JSON pointer
  example NAME | --list
        print the recipe of a built-in example (the files in examples/)
  render DOC.json -o OUT.png|.webp|.jpg|.exr [--light x,y,z] [--size WxH]
      [--camera yaw,pitch,dist[,fovY[,x,y,z]]] [--view model|plane] [--local-light x,y,z]
      [--lut K] [--obj MESH.obj]
        a still through the headless OpenGL renderer (EXR: linear, half float)
  render DOC.json --features [--view model|plane] [--light x,y,z] [--lut K]
        print the feature set and #defines the document's shader program is compiled with
  render --info
        print the OpenGL vendor, renderer and version the renderer gets
  apply DOC.json OPS.json
        apply a JSON array of ops in order and print the resulting document (JSON)
  serve [--host H] [--port P] [--ws-port Q] [--data DIR] [--help]
        run the server: REST, the studio and the WebSocket (docs/protocol.md)

exit status: 0 ok, 1 invalid input (document or stroke), 2 bad command line or unreadable file
)";

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
    (args.empty() ? std::cerr : std::cout) << kUsage;
    return args.empty() ? 2 : 0;
  }
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "fit") return glint::cli::runFit(args);
    if (command == "eval") return glint::cli::runEval(args);
    if (command == "check") return glint::cli::runCheck(args);
    if (command == "example") return glint::cli::runExample(args);
    if (command == "render") return glint::cli::runRender(args);
    if (command == "apply") return glint::cli::runApply(args);
    if (command == "serve") return glint::cli::runServe(args);
  } catch (const std::exception& e) {
    // No path is meant to throw; if one does (out of memory), say so in one line.
    std::cerr << "glint: " << command << ": internal error: " << e.what() << "\n";
    return 3;
  }
  std::cerr << "glint: unknown command '" << command << "'\n" << kUsage;
  return 2;
}
