// Shared by the benchmark harnesses: the machine they ran on, medians, and rewriting their own
// section of docs/performance.md (between <!-- BEGIN name --> and <!-- END name -->).
#pragma once

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace glint::bench {

inline std::string trim(std::string s) {
  const auto notSpace = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), notSpace));
  s.erase(std::find_if(s.rbegin(), s.rend(), notSpace).base(), s.end());
  return s;
}

inline std::string firstLineWith(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return line;
  return "";
}

/// "AMD EPYC ..., 2 cores, Debian GNU/Linux 12 (bookworm), GCC 12.2.0"
inline std::string machineSummary() {
  std::string cpu = "unknown CPU";
  const std::string model = firstLineWith("/proc/cpuinfo", "model name");
  if (const auto colon = model.find(':'); colon != std::string::npos)
    cpu = trim(model.substr(colon + 1));
  int cores = 0;
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("processor", 0) == 0) ++cores;
  if (cores == 0) cores = static_cast<int>(std::thread::hardware_concurrency());
  std::string os = firstLineWith("/etc/os-release", "PRETTY_NAME=");
  if (!os.empty()) os = os.substr(std::string("PRETTY_NAME=").size());
  os.erase(std::remove(os.begin(), os.end(), '"'), os.end());
#if defined(__GNUC__) && !defined(__clang__)
  const std::string compiler = std::string("GCC ") + __VERSION__;
#else
  const std::string compiler = "a non-GCC compiler";
#endif
  return cpu + ", " + std::to_string(cores) + " cores, " + (os.empty() ? "unknown OS" : os) + ", " +
         compiler;
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

/// The head of docs/performance.md, written when the file is new.
inline constexpr const char* kPerformanceHead =
    "# Performance\n"
    "\n"
    "Every number on this page is written by a benchmark program, not by hand. Each section is\n"
    "owned by one benchmark, sits between its `<!-- BEGIN name -->` and `<!-- END name -->`\n"
    "markers (a run rewrites only its own), and names the machine, compiler, build type and the\n"
    "exact command that produced it. Rerun that command to refresh it.\n";

/// Replaces the section `name` (markers included) of the Markdown file at `path` with `body`
/// wrapped in its markers, or appends it. Returns false when the file cannot be written.
inline bool writeSection(const std::filesystem::path& path, const std::string& name,
                         const std::string& body) {
  const std::string begin = "<!-- BEGIN " + name + " -->";
  const std::string end = "<!-- END " + name + " -->";
  std::string doc;
  {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    doc = s.str();
  }
  if (trim(doc).empty()) doc = kPerformanceHead;
  const std::string section = begin + "\n" + body + "\n" + end;
  const std::size_t b = doc.find(begin);
  const std::size_t e = b == std::string::npos ? std::string::npos : doc.find(end, b);
  if (b != std::string::npos && e != std::string::npos) {
    doc.replace(b, e + end.size() - b, section);
  } else {
    while (!doc.empty() && doc.back() == '\n') doc.pop_back();
    doc += "\n\n" + section + "\n";
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << doc;
  return static_cast<bool>(out);
}

}  // namespace glint::bench
