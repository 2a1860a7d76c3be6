#include "dozer/dds/profile.hpp"

#include <unistd.h>

#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>

namespace dozer::dds {

namespace fs = std::filesystem;
using eprosima::fastdds::dds::DomainParticipantFactory;

namespace {

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

fs::path resolve_profile_file(const std::string& configured) {
  if (!configured.empty()) {
    if (!fs::is_regular_file(configured)) {
      throw ProfileError("Fast DDS profile file '" + configured + "' does not exist");
    }
    return configured;
  }
  if (const char* env = std::getenv(kProfileEnv); env != nullptr && *env != '\0') {
    if (!fs::is_regular_file(env)) {
      throw ProfileError(std::string("Fast DDS profile file '") + env + "' (from $" + kProfileEnv +
                         ") does not exist");
    }
    return env;
  }
  const fs::path rel = fs::path("deploy") / "fastdds" / "loopback.xml";
  std::vector<fs::path> candidates{rel};
  if (const fs::path dir = executable_dir(); !dir.empty()) {
    candidates.push_back(dir / ".." / ".." / rel);            // build tree: build/bin/x
    candidates.push_back(dir / ".." / "share" / "dozer" / "fastdds" / "loopback.xml");
  }
  candidates.emplace_back("/usr/share/dozer/fastdds/loopback.xml");
  for (const auto& c : candidates) {
    if (fs::is_regular_file(c)) return fs::weakly_canonical(c);
  }
  throw ProfileError("no Fast DDS profile file: give --profile-file, set $" +
                     std::string(kProfileEnv) + " or install deploy/fastdds/loopback.xml");
}

std::string expand_variables(const std::string& text, const std::string& source_name,
                             const char* (*lookup)(const char*)) {
  std::string out;
  out.reserve(text.size());
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (c == '$' && i + 1 < text.size() && text[i + 1] == '{') {
      const std::size_t end = text.find('}', i + 2);
      if (end == std::string::npos) {
        throw ProfileError(source_name + ":" + std::to_string(line) + ": unterminated ${");
      }
      const std::string name = text.substr(i + 2, end - i - 2);
      const char* value = lookup(name.c_str());
      if (value == nullptr || *value == '\0') {
        throw ProfileError(source_name + ":" + std::to_string(line) + ": ${" + name +
                           "} is not set in the environment");
      }
      out += value;
      i = end;
      continue;
    }
    out += c;
  }
  return out;
}

void load_profiles(const fs::path& file) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  const std::lock_guard lock(mutex);
  const std::string key = fs::weakly_canonical(file).string();
  if (loaded.count(key) != 0) return;

  std::ifstream in(file);
  if (!in) throw ProfileError("cannot read Fast DDS profile file '" + file.string() + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string xml = expand_variables(
      buffer.str(), file.string(), [](const char* n) -> const char* { return std::getenv(n); });
  auto* factory = DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_string(xml.c_str(), xml.size()) != ReturnCode_t::RETCODE_OK) {
    throw ProfileError("Fast DDS rejected profile file '" + file.string() +
                       "' (malformed XML or unknown element)");
  }
  loaded.insert(key);
}

}  // namespace dozer::dds
